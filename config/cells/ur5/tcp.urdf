<?xml version="1.0"?>
<!-- The tool centre point make_cell placed between the fingertips (z: approach, x: closing). -->
<robot name="tfg_base_link_tcp">
  <link name="tfg_base_link_tcp"/>
</robot>
