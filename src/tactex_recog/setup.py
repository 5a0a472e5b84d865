from setuptools import find_packages, setup

package_name = 'tactex_recog'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='tactex developers',
    maintainer_email='tactex@example.org',
    description='Superquadric fitting, surface reconstruction and recognition from tactile point sets.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'recognition = tactex_recog.recog_node:main',
        ],
    },
)
