<?xml version="1.0" encoding="UTF-8"?>
<!--
  Example 6: point, directional and spot lights, with colours.

  White objects on a white floor, so that what you see is the colour of the lights:
    - a directional light, dim blue (like moonlight): it lights everything from one
      direction, as if from infinitely far away; dirX/dirY/dirZ point TOWARDS the light;
    - a point light, orange, at the small orange ball: it shines in every direction from
      its position (posX, posY, posZ);
    - a spot light, green, above the right-hand sphere: a point light limited to a cone
      around its direction (dirX, dirY, dirZ: the way it shines), "cutoff" degrees
      from its axis, with a hard edge (the circle on the floor).
  R, G, B on a <light> set its diffuse and specular colour (0..255; white if left out).
  There is no attenuation: a light is as bright far away as near.
  Shadows are not drawn (fixed-function OpenGL does not draw them).

      vkengine models 06_lights.xml
      vkengine 06_lights.xml
-->
<world>
    <window width="800" height="600"/>
    <camera>
        <position x="0" y="6" z="9"/>
        <lookAt x="0" y="1" z="0"/>
        <up x="0" y="1" z="0"/>
        <projection fov="50" near="1" far="100"/>
    </camera>
    <lights>
        <light type="directional" dirX="-0.5" dirY="1" dirZ="0.4" R="50" G="70" B="160"/>
        <light type="point" posX="-2.2" posY="1.6" posZ="1.6" R="255" G="140" B="40"/>
        <light type="spot" posX="2.5" posY="3.6" posZ="0" dirX="0" dirY="-1" dirZ="0"
               cutoff="27" R="60" G="255" B="90"/>
    </lights>

    <!-- The floor. The materials here have no ambient colour, so that only the lights
         show (the default ambient, 50, would light everything a little grey). -->
    <group>
        <models>
            <model file="models/floor.3d"> <!-- generator plane 16 8 models/floor.3d -->
                <color><diffuse R="230" G="230" B="230"/><ambient R="0" G="0" B="0"/></color>
            </model>
        </models>
    </group>

    <!-- Three white spheres and a white box, shiny (white specular, shininess 40). -->
    <group>
        <transform><translate x="-3.5" y="1" z="-0.5"/></transform>
        <models>
            <model file="models/ball.3d"> <!-- generator sphere 1 24 12 models/ball.3d -->
                <color><diffuse R="230" G="230" B="230"/><ambient R="0" G="0" B="0"/><specular R="255" G="255" B="255"/><shininess value="40"/></color>
            </model>
        </models>
    </group>
    <group>
        <transform><translate x="-0.5" y="0.8" z="-1"/><rotate angle="25" x="0" y="1" z="0"/><scale x="1.6" y="1.6" z="1.6"/></transform>
        <models>
            <model file="models/cube.3d"> <!-- generator box 1 1 models/cube.3d -->
                <color><diffuse R="230" G="230" B="230"/><ambient R="0" G="0" B="0"/><specular R="255" G="255" B="255"/><shininess value="40"/></color>
            </model>
        </models>
    </group>
    <group>
        <transform><translate x="2.5" y="1" z="0"/></transform>
        <models>
            <model file="models/ball.3d"> <!-- generator sphere 1 24 12 models/ball.3d -->
                <color><diffuse R="230" G="230" B="230"/><ambient R="0" G="0" B="0"/><specular R="255" G="255" B="255"/><shininess value="40"/></color>
            </model>
        </models>
    </group>

    <!-- Markers: an emissive ball where the point light is (emissive colours are drawn
         as they are, lit by no light), and a small cone for the spot lamp. -->
    <group>
        <transform><translate x="-2.2" y="1.6" z="1.6"/><scale x="0.12" y="0.12" z="0.12"/></transform>
        <models>
            <model file="models/ball.3d"> <!-- generator sphere 1 24 12 models/ball.3d -->
                <color><diffuse R="0" G="0" B="0"/><ambient R="0" G="0" B="0"/><emissive R="255" G="150" B="60"/></color>
            </model>
        </models>
    </group>
    <group>
        <transform><translate x="2.5" y="3.6" z="0"/><scale x="0.25" y="0.25" z="0.25"/></transform>
        <models>
            <model file="models/cone.3d"> <!-- generator cone 1 2 32 4 models/cone.3d -->
                <color><diffuse R="0" G="0" B="0"/><ambient R="0" G="0" B="0"/><emissive R="90" G="255" B="120"/></color>
            </model>
        </models>
    </group>
</world>
