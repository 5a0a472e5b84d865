from setuptools import find_packages, setup

package_name = 'tactex_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # the default parameters (a link to the checkout's config/tactex.yaml) for installs that are not editable
        ('share/' + package_name + '/config', ['config/tactex.yaml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='tactex developers',
    maintainer_email='tactex@example.org',
    description='Orchestrator, bag recorder, evaluation and the tactex CLI.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'recorder = tactex_bringup.recorder_node:main',
            'tactex = tactex_bringup.cli:main',
        ],
    },
)
