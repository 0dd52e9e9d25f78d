<?xml version="1.0" encoding="UTF-8"?>
<!--
  Example 7: the Utah teapot, from Bezier patches.

  models/teapot.patch holds the teapot as 32 bicubic Bezier patches: the first line is
  the number of patches, then one line per patch with the indices of its 16 control
  points, then the number of control points and one "x, y, z" line per point. The
  generator evaluates each patch on a grid of TESSELLATION x TESSELLATION squares:

      generator patch models/teapot.patch 10 models/teapot.3d

  (try 2, 4 or 20: higher is smoother and slower). The teapot is modelled with Z up, so
  the scene turns it by -90 degrees about X to stand it on the floor.

      vkengine models 07_teapot.xml
      vkengine 07_teapot.xml
-->
<world>
    <window width="800" height="600"/>
    <camera>
        <position x="0" y="4.5" z="8"/>
        <lookAt x="0.2" y="1.2" z="0"/>
        <up x="0" y="1" z="0"/>
        <projection fov="50" near="1" far="100"/>
    </camera>
    <lights>
        <light type="directional" dirX="0.6" dirY="1" dirZ="0.7"/>
        <light type="point" posX="-5" posY="3" posZ="2" R="80" G="100" B="160"/>
    </lights>

    <group>
        <models>
            <model file="models/floor.3d"> <!-- generator plane 16 8 models/floor.3d -->
                <color><diffuse R="120" G="120" B="130"/><ambient R="30" G="30" B="34"/></color>
            </model>
        </models>
    </group>

    <group>
        <transform>
            <rotate angle="-25" x="0" y="1" z="0"/>
            <rotate angle="-90" x="1" y="0" z="0"/>
        </transform>
        <models>
            <!-- Paths in a generator comment are relative to the scene's folder, like the
                 model's own file name. -->
            <model file="models/teapot.3d"> <!-- generator patch models/teapot.patch 10 models/teapot.3d -->
                <!-- A glossy red: white specular with a high shininess gives small, sharp
                     highlights (try 5 for a broad, dull one). -->
                <color>
                    <diffuse R="200" G="30" B="30"/><ambient R="50" G="8" B="8"/>
                    <specular R="255" G="255" B="255"/><shininess value="80"/>
                </color>
            </model>
        </models>
    </group>
</world>
