<?xml version="1.0" encoding="UTF-8"?>
<!-- Broken: the femur's size_mm on line 5 has a negative length and a zero width. -->
<body name="leg" version="1.0">
  <joint name="world_femur" type="fixed">
    <graphic name="femur" shape="femur" size_mm="-400 0 80"/>
  </joint>
</body>
