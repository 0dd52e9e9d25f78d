<?xml version="1.0" encoding="UTF-8"?>
<!--
  Example 5: textures.

  A <texture file="..."/> inside a <model> wraps an image around it, by the model's
  texture coordinates (s, t) that the generator wrote for each vertex. The image's
  bottom-left corner is (s, t) = (0, 0), its top-right corner (1, 1).

    the floor (a plane):  uv_grid.png once over the whole square; red grows along s
                          (to +X), green along t (to -Z), a white cross at the centre
    the box:              bricks.png on each face, upright on the sides
    the sphere:           earth.png, a world map (longitude along s, latitude along t)
    the cylinder:         uv_grid.png around its side, the inscribed disc on its caps

  The texture multiplies the whole lit colour, so give a textured model a white-ish
  diffuse colour (the default, 200, is slightly grey) to see the image as it is.
  The images are made by textures/make_textures.py (run it to remake them).

      vkengine models 05_textures.xml
      vkengine 05_textures.xml
-->
<world>
    <window width="800" height="600"/>
    <camera>
        <position x="0" y="5" z="7.5"/>
        <lookAt x="0" y="0.6" z="0"/>
        <up x="0" y="1" z="0"/>
        <projection fov="55" near="1" far="100"/>
    </camera>
    <lights>
        <light type="directional" dirX="0.4" dirY="1" dirZ="0.8"/>
    </lights>

    <group>
        <transform><scale x="0.6" y="1" z="0.6"/></transform>
        <models>
            <model file="models/floor.3d"> <!-- generator plane 16 8 models/floor.3d -->
                <texture file="textures/uv_grid.png"/>
                <color><diffuse R="255" G="255" B="255"/><ambient R="60" G="60" B="60"/></color>
            </model>
        </models>
    </group>

    <group>
        <transform>
            <translate x="-3" y="1" z="0"/>
            <rotate angle="30" x="0" y="1" z="0"/>
            <scale x="1.6" y="1.6" z="1.6"/>
        </transform>
        <models>
            <model file="models/cube.3d"> <!-- generator box 1 1 models/cube.3d -->
                <texture file="textures/bricks.png"/>
                <color><diffuse R="255" G="255" B="255"/><ambient R="60" G="60" B="60"/></color>
            </model>
        </models>
    </group>

    <group>
        <transform>
            <translate x="0" y="1.3" z="0"/>
            <!-- Turn the globe so that its seam (s = 0, on +Z) faces away from us. -->
            <rotate angle="200" x="0" y="1" z="0"/>
            <scale x="1.2" y="1.2" z="1.2"/>
        </transform>
        <models>
            <model file="models/globe.3d"> <!-- generator sphere 1 48 24 models/globe.3d -->
                <texture file="textures/earth.png"/>
                <color>
                    <diffuse R="255" G="255" B="255"/><ambient R="50" G="50" B="50"/>
                    <specular R="80" G="80" B="80"/><shininess value="30"/>
                </color>
            </model>
        </models>
    </group>

    <group>
        <transform><translate x="3" y="0" z="0"/></transform>
        <models>
            <model file="models/cylinder.3d"> <!-- generator cylinder 0.9 2 32 2 models/cylinder.3d -->
                <texture file="textures/uv_grid.png"/>
                <color><diffuse R="255" G="255" B="255"/><ambient R="60" G="60" B="60"/></color>
            </model>
        </models>
    </group>
</world>
