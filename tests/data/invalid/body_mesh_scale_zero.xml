<?xml version="1.0" encoding="UTF-8"?>
<!-- Broken: the femur's mesh_scale on line 5 has a zero factor, which flattens the mesh. -->
<body name="leg" version="1.0">
  <joint name="world_femur" type="fixed">
    <graphic name="femur" shape="femur" mesh="r_femur.vtp" mesh_scale="1000 0 1000"/>
  </joint>
</body>
