<?xml version="1.0" encoding="UTF-8"?>
<!--
  Example 11: a scene without lights is drawn in wireframe.

  This file has no <lights> element, so the engine draws it as the course's engine does:
  every triangle's edges as white lines, unlit. It is the best way to see how the
  generator divided each shape: the sphere's slices and stacks (and the fans of
  triangles at its poles), the cone's stacks, the box's grid on each face.

  The file names follow the course's habit of writing the command in the name
  (sphere_1_10_10.3d is "generator sphere 1 10 10 sphere_1_10_10.3d"); "vkengine models"
  would understand those names even without the comments.

  In any scene, "F" in the window cycles filled / wireframe / points.

      vkengine models 11_wireframe.xml
      vkengine 11_wireframe.xml
-->
<world>
    <window width="800" height="600"/>
    <camera>
        <position x="0" y="3" z="7"/>
        <lookAt x="0" y="0.2" z="0"/>
        <up x="0" y="1" z="0"/>
        <projection fov="50" near="1" far="100"/>
    </camera>
    <group>
        <transform><translate x="-2.6" y="0" z="0"/><rotate angle="30" x="0" y="1" z="0"/></transform>
        <models>
            <model file="models/box_1.6_3.3d"/> <!-- generator box 1.6 3 models/box_1.6_3.3d -->
        </models>
    </group>
    <group>
        <models>
            <model file="models/sphere_1_10_10.3d"/> <!-- generator sphere 1 10 10 models/sphere_1_10_10.3d -->
        </models>
    </group>
    <group>
        <transform><translate x="2.6" y="-1" z="0"/></transform>
        <models>
            <model file="models/cone_1_2_10_3.3d"/> <!-- generator cone 1 2 10 3 models/cone_1_2_10_3.3d -->
        </models>
    </group>
</world>
