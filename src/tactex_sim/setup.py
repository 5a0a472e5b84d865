from setuptools import find_packages, setup

package_name = 'tactex_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    package_data={package_name: ['urdf/*.urdf']},
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='tactex developers',
    maintainer_email='tactex@example.org',
    description='PyBullet simulation of the tactex hand and object, and the tactile sensor model.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'sim = tactex_sim.sim_node:main',
            'tactile = tactex_sim.tactile_node:main',
        ],
    },
)
