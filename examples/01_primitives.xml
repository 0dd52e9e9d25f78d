<?xml version="1.0" encoding="UTF-8"?>
<!--
  Example 1: the generator's primitives.

  Every shape the project's generator makes, side by side, each in its own colour:
    back row:  plane, box, sphere, cone
    front row: cylinder, torus, ring
  (The generator has one more shape, "stars", a sky of small triangles: see example 10.)

  Make the models, then render:
      vkengine models 01_primitives.xml        (runs the generator commands written below)
      vkengine 01_primitives.xml               (a window; add -o out.png for a picture)

  Each <model> line carries a comment "generator SHAPE ARGS... FILE": that is the command
  that makes the file, and "vkengine models" reads it. Try changing the numbers (more
  slices, fewer stacks) and run "vkengine models" again: it remakes the models that changed.
-->
<world>
    <!-- The window (and the default picture size) in pixels. -->
    <window width="800" height="600"/>

    <!-- The camera: where it stands, what it looks at, which way is up, and the
         perspective (vertical field of view in degrees, near and far clipping planes). -->
    <camera>
        <position x="0" y="7.5" z="8.5"/>
        <lookAt x="0" y="-0.3" z="0"/>
        <up x="0" y="1" z="0"/>
        <projection fov="55" near="1" far="100"/>
    </camera>

    <!-- With a <lights> element the scene is drawn filled and lit (without one, the
         course's engine draws white wireframe). One directional light is enough here:
         dirX/dirY/dirZ point from the scene TOWARDS the light (up, right, front). -->
    <lights>
        <light type="directional" dirX="0.4" dirY="1" dirZ="0.7"/>
    </lights>

    <!-- Back row, z = -2. Each shape is a <group> with its own <transform>: the
         translate moves it to its place. -->
    <group>
        <transform><translate x="-4.5" y="0" z="-1.8"/>
            <!-- The plane lies flat on XZ facing +Y; tilt it 30 degrees towards us. -->
            <rotate angle="30" x="1" y="0" z="0"/>
        </transform>
        <models>
            <model file="models/plane.3d"> <!-- generator plane 2 4 models/plane.3d -->
                <!-- <color> is the material: diffuse (the lit colour), ambient (what shows
                     in the shadow), specular (highlights), all on a 0..255 scale. -->
                <color><diffuse R="230" G="230" B="230"/><ambient R="60" G="60" B="60"/></color>
            </model>
        </models>
    </group>
    <group>
        <transform><translate x="-1.5" y="0" z="-1.8"/>
            <rotate angle="30" x="0" y="1" z="0"/>
        </transform>
        <models>
            <model file="models/box.3d"> <!-- generator box 1.8 2 models/box.3d -->
                <color><diffuse R="220" G="60" B="50"/><ambient R="60" G="15" B="12"/></color>
            </model>
        </models>
    </group>
    <group>
        <transform><translate x="1.5" y="0" z="-1.8"/></transform>
        <models>
            <model file="models/sphere.3d"> <!-- generator sphere 1 32 16 models/sphere.3d -->
                <!-- A white specular colour and a shininess make a small bright highlight. -->
                <color>
                    <diffuse R="60" G="170" B="70"/><ambient R="15" G="45" B="18"/>
                    <specular R="255" G="255" B="255"/><shininess value="60"/>
                </color>
            </model>
        </models>
    </group>
    <group>
        <!-- The cone's base is on y = 0 and its apex at y = HEIGHT: move it down by half its
             height so that it is centred like the others. -->
        <transform><translate x="4.5" y="-1" z="-1.8"/></transform>
        <models>
            <model file="models/cone.3d"> <!-- generator cone 1 2 32 4 models/cone.3d -->
                <color><diffuse R="240" G="190" B="40"/><ambient R="60" G="48" B="10"/></color>
            </model>
        </models>
    </group>

    <!-- Front row, z = 2. -->
    <group>
        <transform><translate x="-3.5" y="-1" z="2.2"/></transform>
        <models>
            <model file="models/cylinder.3d"> <!-- generator cylinder 0.9 2 32 2 models/cylinder.3d -->
                <color><diffuse R="60" G="110" B="230"/><ambient R="15" G="28" B="60"/></color>
            </model>
        </models>
    </group>
    <group>
        <transform><translate x="0" y="0" z="2.2"/>
            <!-- The torus goes around Y; stand it up a little so that we see its hole. -->
            <rotate angle="50" x="1" y="0" z="0"/>
        </transform>
        <models>
            <model file="models/torus.3d"> <!-- generator torus 1 0.4 32 16 models/torus.3d -->
                <color><diffuse R="180" G="70" B="220"/><ambient R="45" G="18" B="55"/></color>
            </model>
        </models>
    </group>
    <group>
        <transform><translate x="3.5" y="0" z="2.2"/>
            <!-- The ring is a flat annulus in XZ, visible from both sides (planetary rings). -->
            <rotate angle="40" x="1" y="0" z="0"/>
        </transform>
        <models>
            <model file="models/ring.3d"> <!-- generator ring 0.5 1.1 48 models/ring.3d -->
                <color><diffuse R="60" G="210" B="210"/><ambient R="15" G="52" B="52"/></color>
            </model>
        </models>
    </group>
</world>
