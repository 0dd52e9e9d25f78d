<?xml version="1.0" encoding="UTF-8"?>
<!--
  Example 10: a solar system in small.

  Everything the other examples show, together: a tree of groups (a moon inside its
  planet's group, so it follows the planet), Catmull-Rom orbits, timed spins, textures,
  a translucent ring, an emissive Sun with the scene's one point light at its centre,
  and a sky of stars. (Sizes and distances are not to scale: the real ones would make the
  planets specks; scenes/solar_system.xml is the big version.)

  models (the table "vkengine models" reads: file, then the generator command):
      models/globe.3d        generator sphere 1 48 24 models/globe.3d
      models/ball.3d         generator sphere 1 24 12 models/ball.3d
      models/saturn_ring.3d  generator ring 1.2 2.3 64 models/saturn_ring.3d
      models/stars.3d        generator stars 1500 80 models/stars.3d
  textures: textures/make_textures.py writes textures/*.png

      vkengine models 10_solar_system.xml
      vkengine 10_solar_system.xml
-->
<world>
    <window width="800" height="600"/>
    <camera>
        <position x="0" y="12" z="13"/>
        <lookAt x="0" y="-1" z="-0.5"/>
        <up x="0" y="1" z="0"/>
        <projection fov="62" near="0.5" far="200"/>
    </camera>
    <!-- The Sun's light: a point light at the origin, where the Sun is. -->
    <lights>
        <light type="point" posX="0" posY="0" posZ="0"/>
    </lights>

    <!-- The sky: 1500 small triangles on a sphere of radius 80 around the scene, facing
         in. Their texture coordinates pick a brightness and a colour from star_ramp.png;
         an emissive material (and no diffuse) draws them as they are, unlit. -->
    <group>
        <models>
            <model file="models/stars.3d">
                <texture file="textures/star_ramp.png"/>
                <color><diffuse R="0" G="0" B="0"/><ambient R="0" G="0" B="0"/><emissive R="255" G="255" B="255"/></color>
            </model>
        </models>
    </group>

    <!-- The Sun: emissive, so it glows whatever the light (the light is inside it). -->
    <group>
        <transform>
            <rotate time="20" x="0" y="1" z="0"/>
            <scale x="1.6" y="1.6" z="1.6"/>
        </transform>
        <models>
            <model file="models/globe.3d">
                <texture file="textures/sun.png"/>
                <color><diffuse R="0" G="0" B="0"/><ambient R="0" G="0" B="0"/><emissive R="255" G="255" B="255"/></color>
            </model>
        </models>
    </group>

    <!-- The Earth: its group follows a circle of radius 4 (8 points) once every 12 s.
         Inside, the planet spins (its own leaf group) and the Moon's group orbits it. -->
    <group>
        <transform>
            <translate time="12">
                <point x="3.939" y="0" z="-0.695"/> <point x="2.294" y="0" z="-3.277"/>
                <point x="-0.695" y="0" z="-3.939"/> <point x="-3.277" y="0" z="-2.294"/>
                <point x="-3.939" y="0" z="0.695"/> <point x="-2.294" y="0" z="3.277"/>
                <point x="0.695" y="0" z="3.939"/> <point x="3.277" y="0" z="2.294"/>
            </translate>
        </transform>
        <group>
            <transform>
                <rotate angle="23.4" x="0" y="0" z="1"/>
                <rotate time="3" x="0" y="1" z="0"/>
                <scale x="0.6" y="0.6" z="0.6"/>
            </transform>
            <models>
                <model file="models/globe.3d"><texture file="textures/earth.png"/><color><diffuse R="255" G="255" B="255"/><ambient R="20" G="20" B="20"/></color></model>
            </models>
        </group>
        <!-- The Moon: rotate, then translate, is an orbit around the Earth (a turn every
             2 s); being inside the Earth's group, it goes round the Sun with it. -->
        <group>
            <transform>
                <rotate time="2" x="0" y="1" z="0"/>
                <translate x="1.1" y="0" z="0"/>
                <scale x="0.18" y="0.18" z="0.18"/>
            </transform>
            <models>
                <model file="models/ball.3d"><texture file="textures/moon.png"/><color><diffuse R="255" G="255" B="255"/><ambient R="20" G="20" B="20"/></color></model>
            </models>
        </group>
    </group>

    <!-- Mars: a circle of radius 6, once every 18 s. -->
    <group>
        <transform>
            <translate time="18">
                <point x="-3.441" y="0" z="-4.915"/> <point x="-5.909" y="0" z="-1.042"/>
                <point x="-4.915" y="0" z="3.441"/> <point x="-1.042" y="0" z="5.909"/>
                <point x="3.441" y="0" z="4.915"/> <point x="5.909" y="0" z="1.042"/>
                <point x="4.915" y="0" z="-3.441"/> <point x="1.042" y="0" z="-5.909"/>
            </translate>
            <rotate time="3.1" x="0" y="1" z="0"/>
            <scale x="0.45" y="0.45" z="0.45"/>
        </transform>
        <models>
            <model file="models/globe.3d"><texture file="textures/mars.png"/><color><diffuse R="255" G="255" B="255"/><ambient R="20" G="20" B="20"/></color></model>
        </models>
    </group>

    <!-- Jupiter: radius 8.5, once every 30 s. -->
    <group>
        <transform>
            <translate time="30">
                <point x="-7.987" y="0" z="2.907"/> <point x="-3.592" y="0" z="7.704"/>
                <point x="2.907" y="0" z="7.987"/> <point x="7.704" y="0" z="3.592"/>
                <point x="7.987" y="0" z="-2.907"/> <point x="3.592" y="0" z="-7.704"/>
                <point x="-2.907" y="0" z="-7.987"/> <point x="-7.704" y="0" z="-3.592"/>
            </translate>
            <rotate time="1.5" x="0" y="1" z="0"/>
            <scale x="1" y="1" z="1"/>
        </transform>
        <models>
            <model file="models/globe.3d"><texture file="textures/jupiter.png"/><color><diffuse R="255" G="255" B="255"/><ambient R="20" G="20" B="20"/></color></model>
        </models>
    </group>

    <!-- Saturn and its rings, tilted together: radius 11.5, once every 45 s. The ring's
         texture has transparent gaps (alpha), so it is drawn blended over what is behind. -->
    <group>
        <transform>
            <translate time="45">
                <point x="5.750" y="0" z="-9.959"/> <point x="-2.976" y="0" z="-11.108"/>
                <point x="-9.959" y="0" z="-5.750"/> <point x="-11.108" y="0" z="2.976"/>
                <point x="-5.750" y="0" z="9.959"/> <point x="2.976" y="0" z="11.108"/>
                <point x="9.959" y="0" z="5.750"/> <point x="11.108" y="0" z="-2.976"/>
            </translate>
            <rotate angle="20" x="1" y="0" z="1"/>
            <scale x="0.8" y="0.8" z="0.8"/>
        </transform>
        <group>
            <transform><rotate time="1.7" x="0" y="1" z="0"/></transform>
            <models>
                <model file="models/globe.3d"><texture file="textures/saturn.png"/><color><diffuse R="255" G="255" B="255"/><ambient R="20" G="20" B="20"/></color></model>
            </models>
        </group>
        <group>
            <models>
                <model file="models/saturn_ring.3d"><texture file="textures/ring.png"/><color><diffuse R="255" G="255" B="255"/><ambient R="20" G="20" B="20"/></color></model>
            </models>
        </group>
    </group>
</world>
