<?xml version="1.0" encoding="UTF-8"?>
<!--
  Example 4: following a Catmull-Rom curve, <translate time="..." align="true">.

  A <translate> with a time and four or more <point>s moves its group along the closed
  Catmull-Rom curve through those points, once every "time" seconds. The curve passes
  through every point (the small yellow balls) and is smooth at each of them; it closes
  from the last point back to the first.

  align="true" also turns the model so that its X axis points along the curve (the way
  it is going). The blue arrow is aligned: it always flies nose first. The grey arrow
  follows the same curve without align (at another speed): it keeps facing +X whatever
  way it moves. Both arrows are cones turned so that their tip points along +X.

      vkengine models 04_catmull_rom.xml
      vkengine 04_catmull_rom.xml            (press P in the window to draw the curve)
-->
<world>
    <window width="800" height="600"/>
    <camera>
        <position x="0" y="6" z="7.5"/>
        <lookAt x="0" y="1" z="0"/>
        <up x="0" y="1" z="0"/>
        <projection fov="55" near="1" far="100"/>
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

    <!-- The aligned arrow: a figure of eight through 8 points, once every 8 seconds. -->
    <group>
        <transform>
            <translate time="8" align="true">
                    <point x="0" y="2.3" z="0"/>
                    <point x="3.182" y="2.095" z="2.6"/>
                    <point x="4.5" y="1.6" z="0"/>
                    <point x="3.182" y="1.105" z="-2.6"/>
                    <point x="0" y="0.9" z="-0"/>
                    <point x="-3.182" y="1.105" z="2.6"/>
                    <point x="-4.5" y="1.6" z="0"/>
                    <point x="-3.182" y="2.095" z="-2.6"/>
            </translate>
            <!-- Applied to the cone before the path: lay it down so that its apex (on +Y)
                 points along +X, and centre it on its length (its height is 2, scaled 0.9). -->
            <rotate angle="-90" x="0" y="0" z="1"/>
            <scale x="0.45" y="0.9" z="0.45"/>
            <translate x="0" y="-1" z="0"/>
        </transform>
        <models>
            <model file="models/cone.3d"> <!-- generator cone 1 2 32 4 models/cone.3d -->
                <color>
                    <diffuse R="40" G="120" B="240"/><ambient R="10" G="30" B="60"/>
                    <specular R="255" G="255" B="255"/><shininess value="30"/>
                </color>
            </model>
        </models>
    </group>

    <!-- The same curve without align, once every 13 seconds: the arrow only moves. -->
    <group>
        <transform>
            <translate time="13">
                    <point x="0" y="2.3" z="0"/>
                    <point x="3.182" y="2.095" z="2.6"/>
                    <point x="4.5" y="1.6" z="0"/>
                    <point x="3.182" y="1.105" z="-2.6"/>
                    <point x="0" y="0.9" z="-0"/>
                    <point x="-3.182" y="1.105" z="2.6"/>
                    <point x="-4.5" y="1.6" z="0"/>
                    <point x="-3.182" y="2.095" z="-2.6"/>
            </translate>
            <rotate angle="-90" x="0" y="0" z="1"/>
            <scale x="0.45" y="0.9" z="0.45"/>
            <translate x="0" y="-1" z="0"/>
        </transform>
        <models>
            <model file="models/cone.3d"> <!-- generator cone 1 2 32 4 models/cone.3d -->
                <color><diffuse R="170" G="170" B="170"/><ambient R="40" G="40" B="40"/></color>
            </model>
        </models>
    </group>

    <!-- The control points, drawn as small glowing balls (emissive: lit by no light). -->
    <group>
        <transform><translate x="0" y="2.3" z="0"/><scale x="0.12" y="0.12" z="0.12"/></transform>
        <models><model file="models/ball.3d"> <!-- generator sphere 1 24 12 models/ball.3d -->
            <color><diffuse R="0" G="0" B="0"/><emissive R="255" G="230" B="90"/></color>
        </model></models>
    </group>
    <group>
        <transform><translate x="3.182" y="2.095" z="2.6"/><scale x="0.12" y="0.12" z="0.12"/></transform>
        <models><model file="models/ball.3d"> <!-- generator sphere 1 24 12 models/ball.3d -->
            <color><diffuse R="0" G="0" B="0"/><emissive R="255" G="230" B="90"/></color>
        </model></models>
    </group>
    <group>
        <transform><translate x="4.5" y="1.6" z="0"/><scale x="0.12" y="0.12" z="0.12"/></transform>
        <models><model file="models/ball.3d"> <!-- generator sphere 1 24 12 models/ball.3d -->
            <color><diffuse R="0" G="0" B="0"/><emissive R="255" G="230" B="90"/></color>
        </model></models>
    </group>
    <group>
        <transform><translate x="3.182" y="1.105" z="-2.6"/><scale x="0.12" y="0.12" z="0.12"/></transform>
        <models><model file="models/ball.3d"> <!-- generator sphere 1 24 12 models/ball.3d -->
            <color><diffuse R="0" G="0" B="0"/><emissive R="255" G="230" B="90"/></color>
        </model></models>
    </group>
    <group>
        <transform><translate x="0" y="0.9" z="-0"/><scale x="0.12" y="0.12" z="0.12"/></transform>
        <models><model file="models/ball.3d"> <!-- generator sphere 1 24 12 models/ball.3d -->
            <color><diffuse R="0" G="0" B="0"/><emissive R="255" G="230" B="90"/></color>
        </model></models>
    </group>
    <group>
        <transform><translate x="-3.182" y="1.105" z="2.6"/><scale x="0.12" y="0.12" z="0.12"/></transform>
        <models><model file="models/ball.3d"> <!-- generator sphere 1 24 12 models/ball.3d -->
            <color><diffuse R="0" G="0" B="0"/><emissive R="255" G="230" B="90"/></color>
        </model></models>
    </group>
    <group>
        <transform><translate x="-4.5" y="1.6" z="0"/><scale x="0.12" y="0.12" z="0.12"/></transform>
        <models><model file="models/ball.3d"> <!-- generator sphere 1 24 12 models/ball.3d -->
            <color><diffuse R="0" G="0" B="0"/><emissive R="255" G="230" B="90"/></color>
        </model></models>
    </group>
    <group>
        <transform><translate x="-3.182" y="2.095" z="-2.6"/><scale x="0.12" y="0.12" z="0.12"/></transform>
        <models><model file="models/ball.3d"> <!-- generator sphere 1 24 12 models/ball.3d -->
            <color><diffuse R="0" G="0" B="0"/><emissive R="255" G="230" B="90"/></color>
        </model></models>
    </group>
</world>
