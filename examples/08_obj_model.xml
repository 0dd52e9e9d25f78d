<?xml version="1.0" encoding="UTF-8"?>
<!--
  Example 8: a model in another format, Wavefront OBJ.

  The engine reads the generator's .3d files (binary PLY) and also models from other
  tools: .obj, .ply, .stl, .off, .glb and .gltf. The generator writes OBJ too, when the
  output name ends in .obj, so this scene's models are OBJ files:

      generator torus 1 0.45 48 24 models/donut.obj
      generator cylinder 2 0.15 48 1 models/plate.obj

  OBJ is a text format: open models/donut.obj in an editor ("v" lines are positions,
  "vn" normals, "vt" texture coordinates, "f" the triangles) or in Blender or MeshLab.
  A model you made in Blender and exported as OBJ or glTF goes in the same way: put it
  in models/ and name it in a <model file="..."/> (and drop the generator comment).

      vkengine models 08_obj_model.xml
      vkengine 08_obj_model.xml
-->
<world>
    <window width="800" height="600"/>
    <camera>
        <position x="0" y="3.4" z="4.6"/>
        <lookAt x="0" y="0.3" z="0"/>
        <up x="0" y="1" z="0"/>
        <projection fov="50" near="0.5" far="100"/>
    </camera>
    <lights>
        <light type="directional" dirX="0.5" dirY="1" dirZ="0.6"/>
        <light type="point" posX="-4" posY="2" posZ="3" R="70" G="70" B="90"/>
    </lights>

    <!-- The plate: a wide, flat cylinder. -->
    <group>
        <models>
            <model file="models/plate.obj"> <!-- generator cylinder 2 0.15 48 1 models/plate.obj -->
                <color><diffuse R="200" G="200" B="205"/><specular R="150" G="150" B="150"/><shininess value="60"/></color>
            </model>
        </models>
    </group>

    <!-- The donut: a torus (centred on the origin, around Y), lifted onto the plate. -->
    <group>
        <transform><translate x="0" y="0.6" z="0"/></transform>
        <models>
            <model file="models/donut.obj"> <!-- generator torus 1 0.45 48 24 models/donut.obj -->
                <color>
                    <diffuse R="190" G="120" B="60"/><ambient R="50" G="30" B="15"/>
                    <specular R="120" G="100" B="80"/><shininess value="20"/>
                </color>
            </model>
        </models>
    </group>
</world>
