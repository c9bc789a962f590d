<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!-- The node as a ROS 2 package: colcon (with colcon-ros-cargo and cargo-ament-build) builds this
     repository's Cargo package in release and installs the executable to lib/hopf_wheelset/, the
     parameter files to share/hopf_wheelset/params/ and the ament index marker (docs/ros.md,
     "Build and run with colcon"). The interface package is msg/ (hopf_wheelset_msgs). -->
<package format="3">
  <name>hopf_wheelset</name>
  <version>0.1.0</version>
  <description>
    The hopf-wheelset node: the Hopf bifurcation (onset of hunting) of a railway wheelset after
    Huilgol, Janus, Lohe and Sag (1984), its branch of periodic orbits and simulated time series,
    published on a ROS 2 graph by a pure-Rust node (ros2-client on RustDDS).
  </description>
  <maintainer email="hopf-wheelset@example.invalid">hopf-wheelset developers</maintainer>
  <license>MIT OR Apache-2.0</license>

  <!-- readers of the node's topics need the interfaces; the node itself is pure Rust -->
  <exec_depend>hopf_wheelset_msgs</exec_depend>

  <export>
    <build_type>ament_cargo</build_type>
  </export>
</package>
