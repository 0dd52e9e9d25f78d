<?xml version="1.0" encoding="UTF-8"?>
<!--
  Example 2: nested transforms (a desk lamp built as a tree of groups).

  A <group> may hold other groups. The transform of a group applies to its own models
  AND to every group inside it, so a child is placed relative to its parent: here the
  elbow sits at the end of the upper arm, the head at the end of the forearm. Change
  one angle (say the shoulder's -25) and everything beyond that joint follows.

  Inside one <transform> the steps are applied as OpenGL does: the LAST one written is
  applied to the model first. "translate, then rotate" (as written) turns the model about
  its own origin and then moves it.

  A scale in a group would stretch its children too. So each arm's box is scaled in a
  group of its own (a leaf group with no children), and the joints are not distorted.

      vkengine models 02_nested_transforms.xml
      vkengine 02_nested_transforms.xml
-->
<world>
    <window width="800" height="600"/>
    <camera>
        <position x="2.5" y="4.5" z="9"/>
        <lookAt x="1.8" y="2" z="0"/>
        <up x="0" y="1" z="0"/>
        <projection fov="50" near="1" far="100"/>
    </camera>
    <lights>
        <light type="directional" dirX="0.5" dirY="1" dirZ="0.8"/>
        <light type="point" posX="-6" posY="6" posZ="4" R="90" G="90" B="110"/>
    </lights>

    <!-- The floor: a plane of 16 x 16 units (the generator's plane is centred, facing +Y). -->
    <group>
        <models>
            <model file="models/floor.3d"> <!-- generator plane 16 8 models/floor.3d -->
                <color><diffuse R="120" G="120" B="130"/><ambient R="30" G="30" B="34"/></color>
            </model>
        </models>
    </group>

    <!-- Level 1: the lamp's base, a flat cylinder standing on the floor. -->
    <group>
        <group>
            <transform><scale x="1.6" y="0.2" z="1.6"/></transform>
            <models>
                <model file="models/cylinder.3d"> <!-- generator cylinder 0.9 2 32 2 models/cylinder.3d -->
                    <color><diffuse R="50" G="50" B="60"/><ambient R="20" G="20" B="24"/></color>
                </model>
            </models>
        </group>

        <!-- Level 2: the shoulder joint, on top of the base (y = 0.4), turned -25 degrees
             about Z (negative: clockwise seen from +Z, so the arm leans towards +X). -->
        <group>
            <transform>
                <translate x="0" y="0.4" z="0"/>
                <rotate angle="-25" x="0" y="0" z="1"/>
            </transform>
            <!-- The joint's ball, scaled in a leaf group of its own. -->
            <group>
                <transform><scale x="0.35" y="0.35" z="0.35"/></transform>
                <models>
                    <model file="models/ball.3d"> <!-- generator sphere 1 24 12 models/ball.3d -->
                        <color><diffuse R="190" G="190" B="200"/><specular R="255" G="255" B="255"/><shininess value="40"/></color>
                    </model>
                </models>
            </group>
            <!-- The upper arm: a unit cube scaled to 0.3 x 3 x 0.3 and lifted by half its
                 length, so that it starts at the joint. Its scale stays in this leaf group. -->
            <group>
                <transform>
                    <translate x="0" y="1.5" z="0"/>
                    <scale x="0.3" y="3" z="0.3"/>
                </transform>
                <models>
                    <model file="models/cube.3d"> <!-- generator box 1 1 models/cube.3d -->
                        <color><diffuse R="235" G="120" B="30"/><ambient R="60" G="30" B="8"/></color>
                    </model>
                </models>
            </group>

            <!-- Level 3: the elbow, at the end of the upper arm (y = 3 in the arm's frame),
                 bent 80 degrees further
                 (the angles add up: the forearm points 105 degrees from straight up). -->
            <group>
                <transform>
                    <translate x="0" y="3" z="0"/>
                    <rotate angle="-80" x="0" y="0" z="1"/>
                </transform>
                <group>
                    <transform><scale x="0.3" y="0.3" z="0.3"/></transform>
                    <models>
                        <model file="models/ball.3d"> <!-- generator sphere 1 24 12 models/ball.3d -->
                            <color><diffuse R="190" G="190" B="200"/><specular R="255" G="255" B="255"/><shininess value="40"/></color>
                        </model>
                    </models>
                </group>
                <group>
                    <transform>
                        <translate x="0" y="1.25" z="0"/>
                        <scale x="0.25" y="2.5" z="0.25"/>
                    </transform>
                    <models>
                        <model file="models/cube.3d"> <!-- generator box 1 1 models/cube.3d -->
                            <color><diffuse R="235" G="120" B="30"/><ambient R="60" G="30" B="8"/></color>
                        </model>
                    </models>
                </group>

                <!-- Level 4: the head, at the end of the forearm, turned back by 125 degrees so
                     that it hangs down. Read its transform from the bottom up: the cone (apex at
                     y = 2) is first moved down by 2, so its apex is at the wrist and its base
                     below; then scaled; then turned and moved to the end of the forearm. -->
                <group>
                    <transform>
                        <translate x="0" y="2.5" z="0"/>
                        <rotate angle="125" x="0" y="0" z="1"/>
                        <scale x="0.6" y="0.5" z="0.6"/>
                        <translate x="0" y="-2" z="0"/>
                    </transform>
                    <models>
                        <model file="models/cone.3d"> <!-- generator cone 1 2 32 4 models/cone.3d -->
                            <color><diffuse R="40" G="140" B="220"/><ambient R="10" G="35" B="55"/></color>
                        </model>
                    </models>
                </group>
            </group>
        </group>
    </group>
</world>
