<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hopf_wheelset_msgs</name>
  <version>0.1.0</version>
  <description>
    Messages and the service of the hopf-wheelset node: the Hopf point (onset of hunting) of a
    railway wheelset, Weber's branch of periodic orbits, simulated time series, and the orbit at a
    requested forward speed, the critical speeds, and the hunting state at a live forward speed.
  </description>
  <maintainer email="hopf-wheelset@example.invalid">hopf-wheelset developers</maintainer>
  <license>MIT OR Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>
  <depend>std_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
