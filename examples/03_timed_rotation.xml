<?xml version="1.0" encoding="UTF-8"?>
<!--
  Example 3: timed rotations, <rotate time="..."/>.

  With time="T" instead of angle, a rotation makes one full turn (360 degrees) every
  T seconds about its axis (x, y, z); a negative T turns the other way. Three things turn
  here, and the order of the steps in a <transform> decides what they do:

    left:   translate, then rotate  -> the cube spins in place where it was moved to
    right:  rotate, then translate  -> the ball is moved out, and that offset is turned:
                                       it orbits around the centre of its group
    middle: a torus tumbling about a tilted axis (1, 1, 0), the other way round (time < 0)

  Run it in a window to watch it move ("vkengine 03_timed_rotation.xml"; Space pauses,
  +/- change the speed, [ and ] step one frame). A still picture is taken at the scene
  time given by the "time" option: the gallery, docs/examples.md, shows the command (it
  starts with two dashes, which an XML comment may not contain).
      vkengine models 03_timed_rotation.xml
      vkengine 03_timed_rotation.xml
-->
<world>
    <window width="800" height="600"/>
    <camera>
        <position x="0" y="4.2" z="8"/>
        <lookAt x="0" y="1" z="0"/>
        <up x="0" y="1" z="0"/>
        <projection fov="50" near="1" far="100"/>
    </camera>
    <lights>
        <light type="directional" dirX="0.3" dirY="1" dirZ="0.6"/>
    </lights>

    <group>
        <models>
            <model file="models/floor.3d"> <!-- generator plane 16 8 models/floor.3d -->
                <color><diffuse R="120" G="120" B="130"/><ambient R="30" G="30" B="34"/></color>
            </model>
        </models>
    </group>

    <!-- Left: spin in place, one turn every 6 seconds about Y (60 degrees a second).
         The textured faces show how far it has turned. -->
    <group>
        <transform>
            <translate x="-3.5" y="1" z="0"/>
            <rotate time="6" x="0" y="1" z="0"/>
            <scale x="1.5" y="1.5" z="1.5"/>
        </transform>
        <models>
            <model file="models/cube.3d"> <!-- generator box 1 1 models/cube.3d -->
                <texture file="textures/uv_grid.png"/>
            </model>
        </models>
    </group>

    <!-- Middle: a torus tumbling about the axis (1, 1, 0), a turn every 5 s backwards. -->
    <group>
        <transform>
            <translate x="0" y="1.3" z="0"/>
            <rotate time="-5" x="1" y="1" z="0"/>
        </transform>
        <models>
            <model file="models/torus.3d"> <!-- generator torus 1 0.4 32 16 models/torus.3d -->
                <color><diffuse R="180" G="70" B="220"/><ambient R="45" G="18" B="55"/></color>
            </model>
        </models>
    </group>

    <!-- Right: an orbit. The post marks the centre; the ball's group first rotates (a turn
         every 4 s), then translates by 1.6 along X: the translation is applied to the ball
         first, then the whole offset is turned about the post. -->
    <group>
        <transform><translate x="3.5" y="0" z="0"/></transform>
        <group>
            <transform><scale x="0.15" y="0.6" z="0.15"/></transform>
            <models>
                <model file="models/cylinder.3d"> <!-- generator cylinder 0.9 2 32 2 models/cylinder.3d -->
                    <color><diffuse R="200" G="200" B="200"/></color>
                </model>
            </models>
        </group>
        <group>
            <transform>
                <translate x="0" y="1" z="0"/>
                <rotate time="4" x="0" y="1" z="0"/>
                <translate x="1.6" y="0" z="0"/>
                <scale x="0.45" y="0.45" z="0.45"/>
            </transform>
            <models>
                <model file="models/ball.3d"> <!-- generator sphere 1 24 12 models/ball.3d -->
                    <color>
                        <diffuse R="240" G="190" B="40"/><ambient R="60" G="48" B="10"/>
                        <specular R="255" G="255" B="255"/><shininess value="40"/>
                    </color>
                </model>
            </models>
        </group>
    </group>
</world>
