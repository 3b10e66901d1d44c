<?xml version="1.0" encoding="utf-8"?>
<!-- The default character of EMBR for Python. Written by characters/default/builder/build.py;
     edit the builder's tables, not this file. -->
<characters xmlns:embr="urn:embr-python:character:1">
  <character name="default">
    <upVector>Z</upVector>
    <embr:avatar file="default.glb"/>
    <embr:rest pose="neutral"/>
    <embr:landmark name="upperLip" vertex="521"/>
    <embr:landmark name="lowerLip" vertex="701"/>
    <embr:alias name="root" joint="root" frame="-0.453561 -0.542478 0.453561 0.542478"/>
    <embr:alias name="spine1" joint="spine05" frame="0.000000 0.000000 0.000000 1.000000"/>
    <embr:alias name="spine2" joint="spine04" frame="-0.000000 0.000000 0.000000 1.000000"/>
    <embr:alias name="spine3" joint="spine02" frame="0.000000 0.000000 0.000000 1.000000"/>
    <embr:alias name="spine4" joint="spine01" frame="-0.000000 0.000000 0.000000 1.000000"/>
    <embr:alias name="neck" joint="neck01" frame="0.000000 0.002905 -0.000000 0.999996"/>
    <embr:alias name="head" joint="head" frame="0.000000 -0.000000 -0.000000 1.000000"/>
    <embr:alias name="headDir" joint="headDir" frame="0.000000 0.000000 0.000000 -1.000000"/>
    <embr:alias name="headEnd" joint="headEnd" frame="0.000000 0.000000 0.000000 -1.000000"/>
    <embr:alias name="lhead_eye" joint="special05.L" frame="-0.000000 0.971580 -0.000000 0.236712"/>
    <embr:alias name="leye" joint="eye.L" frame="0.000000 -0.954130 0.000000 -0.299392"/>
    <embr:alias name="leyeEnd" joint="eyeEnd.L" frame="-0.000000 0.000000 0.000000 -1.000000"/>
    <embr:alias name="rhead_eye" joint="special05.R" frame="-0.000000 -0.971580 0.000000 0.236712"/>
    <embr:alias name="reye" joint="eye.R" frame="0.000000 0.954130 -0.000000 -0.299392"/>
    <embr:alias name="reyeEnd" joint="eyeEnd.R" frame="0.000000 0.000000 0.000000 1.000000"/>
    <embr:alias name="hip.Left" joint="pelvis.L" frame="0.000000 -0.975337 -0.000000 0.220721"/>
    <embr:alias name="femur.Left" joint="upperleg01.L" frame="-0.000000 0.708545 0.000000 0.705666"/>
    <embr:alias name="tibia.Left" joint="lowerleg01.L" frame="0.000000 0.699783 0.000000 0.714355"/>
    <embr:alias name="foot.Left" joint="foot.L" frame="0.000000 0.735946 0.000000 0.677040"/>
    <embr:alias name="hip.Right" joint="pelvis.R" frame="0.000000 0.975337 0.000000 0.220721"/>
    <embr:alias name="femur.Right" joint="upperleg01.R" frame="-0.000000 -0.708545 -0.000000 0.705666"/>
    <embr:alias name="tibia.Right" joint="lowerleg01.R" frame="0.000000 -0.699783 -0.000000 0.714355"/>
    <embr:alias name="foot.Right" joint="foot.R" frame="0.000000 -0.735946 -0.000000 0.677040"/>
    <embr:alias name="lclavicle" joint="clavicle.L" frame="0.000000 -0.700707 0.000000 0.713449"/>
    <embr:alias name="lhumerus" joint="upperarm01.L" frame="-0.033920 -0.650969 0.017860 0.758136"/>
    <embr:alias name="lradius" joint="lowerarm01.L" frame="0.014545 -0.711987 0.014736 0.701887"/>
    <embr:alias name="lhand" joint="wrist.L" frame="0.190820 -0.193382 0.067762 0.960000"/>
    <embr:alias name="1Cp.Left" joint="thumbBase.L" frame="-0.000000 -0.228931 -0.000000 0.973443"/>
    <embr:alias name="1Mcp.Left" joint="finger1-1.L" frame="0.000000 -0.938978 -0.000000 -0.343978"/>
    <embr:alias name="1Prox.Left" joint="finger1-2.L" frame="0.000000 -0.939297 0.000000 -0.343106"/>
    <embr:alias name="1Dist.Left" joint="finger1-3.L" frame="0.000000 -0.998433 -0.000000 -0.055967"/>
    <embr:alias name="2Cp.Left" joint="metacarpal1.L" frame="-0.000000 0.940200 0.000000 0.340623"/>
    <embr:alias name="2Mcp.Left" joint="finger2-1.L" frame="-0.000000 0.983253 0.000000 0.182246"/>
    <embr:alias name="2Prox.Left" joint="finger2-2.L" frame="-0.000000 0.981097 0.000000 0.193516"/>
    <embr:alias name="2Dist.Left" joint="finger2-3.L" frame="-0.000000 0.960898 0.000000 0.276903"/>
    <embr:alias name="3Cp.Left" joint="metacarpal2.L" frame="-0.000000 0.996884 0.000000 0.078887"/>
    <embr:alias name="3Mcp.Left" joint="finger3-1.L" frame="-0.000000 0.973247 0.000000 0.229762"/>
    <embr:alias name="3Prox.Left" joint="finger3-2.L" frame="-0.000000 0.992235 0.000000 0.124375"/>
    <embr:alias name="3Dist.Left" joint="finger3-3.L" frame="-0.000000 0.970164 0.000000 0.242449"/>
    <embr:alias name="4Cp.Left" joint="metacarpal3.L" frame="-0.000000 0.988646 -0.000000 0.150262"/>
    <embr:alias name="4Mcp.Left" joint="finger4-1.L" frame="-0.000000 0.985397 0.000000 0.170273"/>
    <embr:alias name="4Prox.Left" joint="finger4-2.L" frame="-0.000000 0.996226 -0.000000 0.086793"/>
    <embr:alias name="4Dist.Left" joint="finger4-3.L" frame="-0.000000 0.982818 -0.000000 0.184577"/>
    <embr:alias name="5Cp.Left" joint="metacarpal4.L" frame="-0.000000 0.995927 -0.000000 0.090162"/>
    <embr:alias name="5Mcp.Left" joint="finger5-1.L" frame="-0.000000 0.999925 0.000000 -0.012286"/>
    <embr:alias name="5Prox.Left" joint="finger5-2.L" frame="-0.000000 0.999989 0.000000 0.004601"/>
    <embr:alias name="5Dist.Left" joint="finger5-3.L" frame="-0.000000 0.999816 0.000000 -0.019164"/>
    <embr:alias name="rclavicle" joint="clavicle.R" frame="0.000000 0.700707 0.000000 0.713449"/>
    <embr:alias name="rhumerus" joint="upperarm01.R" frame="-0.033920 0.650969 -0.017860 0.758136"/>
    <embr:alias name="rradius" joint="lowerarm01.R" frame="0.014545 0.711987 -0.014736 0.701887"/>
    <embr:alias name="rhand" joint="wrist.R" frame="0.190820 0.193382 -0.067762 0.960000"/>
    <embr:alias name="1Cp.Right" joint="thumbBase.R" frame="-0.000000 0.228931 0.000000 0.973443"/>
    <embr:alias name="1Mcp.Right" joint="finger1-1.R" frame="0.000000 0.938978 0.000000 -0.343978"/>
    <embr:alias name="1Prox.Right" joint="finger1-2.R" frame="0.000000 0.939297 -0.000000 -0.343106"/>
    <embr:alias name="1Dist.Right" joint="finger1-3.R" frame="0.000000 0.998433 0.000000 -0.055967"/>
    <embr:alias name="2Cp.Right" joint="metacarpal1.R" frame="-0.000000 -0.940200 -0.000000 0.340623"/>
    <embr:alias name="2Mcp.Right" joint="finger2-1.R" frame="-0.000000 -0.983253 -0.000000 0.182246"/>
    <embr:alias name="2Prox.Right" joint="finger2-2.R" frame="-0.000000 -0.981097 -0.000000 0.193516"/>
    <embr:alias name="2Dist.Right" joint="finger2-3.R" frame="-0.000000 -0.960898 -0.000000 0.276903"/>
    <embr:alias name="3Cp.Right" joint="metacarpal2.R" frame="-0.000000 -0.996884 -0.000000 0.078887"/>
    <embr:alias name="3Mcp.Right" joint="finger3-1.R" frame="-0.000000 -0.973247 -0.000000 0.229762"/>
    <embr:alias name="3Prox.Right" joint="finger3-2.R" frame="-0.000000 -0.992235 -0.000000 0.124375"/>
    <embr:alias name="3Dist.Right" joint="finger3-3.R" frame="-0.000000 -0.970164 -0.000000 0.242449"/>
    <embr:alias name="4Cp.Right" joint="metacarpal3.R" frame="-0.000000 -0.988646 0.000000 0.150262"/>
    <embr:alias name="4Mcp.Right" joint="finger4-1.R" frame="-0.000000 -0.985397 -0.000000 0.170273"/>
    <embr:alias name="4Prox.Right" joint="finger4-2.R" frame="-0.000000 -0.996226 0.000000 0.086793"/>
    <embr:alias name="4Dist.Right" joint="finger4-3.R" frame="-0.000000 -0.982818 0.000000 0.184577"/>
    <embr:alias name="5Cp.Right" joint="metacarpal4.R" frame="-0.000000 -0.995927 0.000000 0.090162"/>
    <embr:alias name="5Mcp.Right" joint="finger5-1.R" frame="-0.000000 -0.999925 -0.000000 -0.012286"/>
    <embr:alias name="5Prox.Right" joint="finger5-2.R" frame="-0.000000 -0.999989 -0.000000 0.004601"/>
    <embr:alias name="5Dist.Right" joint="finger5-3.R" frame="-0.000000 -0.999816 -0.000000 -0.019164"/>
    <kinematics>
      <jointGroups>
        <jointGroup id="leye" sym="left">
          <joints>
            <joint id="leye">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-25" upperLimit="25" gain="0.01"/>
                <DOF axis="Zaxis" lowerLimit="-35" upperLimit="35" gain="0.01"/>
              </DOFS>
            </joint>
            <joint id="leyeEnd"/>
          </joints>
        </jointGroup>
        <jointGroup id="reye" sym="right">
          <joints>
            <joint id="reye">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-25" upperLimit="25" gain="0.01"/>
                <DOF axis="Zaxis" lowerLimit="-35" upperLimit="35" gain="0.01"/>
              </DOFS>
            </joint>
            <joint id="reyeEnd"/>
          </joints>
        </jointGroup>
        <jointGroup id="head">
          <joints>
            <joint id="head">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-35" upperLimit="45" gain="0.02"/>
                <DOF axis="Yaxis" lowerLimit="-70" upperLimit="70" gain="0.04"/>
                <DOF axis="Zaxis" lowerLimit="-35" upperLimit="35" gain="0.04"/>
              </DOFS>
            </joint>
            <joint id="headDir"/>
            <joint id="headEnd"/>
          </joints>
        </jointGroup>
        <jointGroup id="headNeck">
          <joints>
            <joint id="neck">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-20" upperLimit="25" gain="0.004"/>
                <DOF axis="Yaxis" lowerLimit="-40" upperLimit="40" gain="0.004"/>
                <DOF axis="Zaxis" lowerLimit="-25" upperLimit="25" gain="0.004"/>
              </DOFS>
            </joint>
            <joint id="head">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-35" upperLimit="45" gain="0.02"/>
                <DOF axis="Yaxis" lowerLimit="-70" upperLimit="70" gain="0.04"/>
                <DOF axis="Zaxis" lowerLimit="-35" upperLimit="35" gain="0.04"/>
              </DOFS>
            </joint>
            <joint id="headDir"/>
            <joint id="headEnd"/>
          </joints>
        </jointGroup>
        <jointGroup id="headThorax">
          <joints>
            <joint id="spine3">
              <DOFS>
                <DOF axis="Yaxis" lowerLimit="-10" upperLimit="10" gain="0.002"/>
              </DOFS>
            </joint>
            <joint id="spine4">
              <DOFS>
                <DOF axis="Yaxis" lowerLimit="-10" upperLimit="10" gain="0.003"/>
              </DOFS>
            </joint>
            <joint id="neck">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-20" upperLimit="25" gain="0.004"/>
                <DOF axis="Yaxis" lowerLimit="-40" upperLimit="40" gain="0.004"/>
                <DOF axis="Zaxis" lowerLimit="-25" upperLimit="25" gain="0.004"/>
              </DOFS>
            </joint>
            <joint id="head">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-35" upperLimit="45" gain="0.02"/>
                <DOF axis="Yaxis" lowerLimit="-70" upperLimit="70" gain="0.04"/>
                <DOF axis="Zaxis" lowerLimit="-35" upperLimit="35" gain="0.04"/>
              </DOFS>
            </joint>
            <joint id="headDir"/>
            <joint id="headEnd"/>
          </joints>
        </jointGroup>
        <jointGroup id="headAbdomen">
          <joints>
            <joint id="spine1">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-6" upperLimit="6" gain="0.001"/>
                <DOF axis="Zaxis" lowerLimit="-6" upperLimit="6" gain="0.001"/>
              </DOFS>
            </joint>
            <joint id="spine2">
              <DOFS>
                <DOF axis="Yaxis" lowerLimit="-8" upperLimit="8" gain="0.002"/>
              </DOFS>
            </joint>
            <joint id="spine3">
              <DOFS>
                <DOF axis="Yaxis" lowerLimit="-10" upperLimit="10" gain="0.002"/>
              </DOFS>
            </joint>
            <joint id="spine4">
              <DOFS>
                <DOF axis="Yaxis" lowerLimit="-10" upperLimit="10" gain="0.003"/>
              </DOFS>
            </joint>
            <joint id="neck">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-20" upperLimit="25" gain="0.004"/>
                <DOF axis="Yaxis" lowerLimit="-40" upperLimit="40" gain="0.004"/>
                <DOF axis="Zaxis" lowerLimit="-25" upperLimit="25" gain="0.004"/>
              </DOFS>
            </joint>
            <joint id="head">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-35" upperLimit="45" gain="0.02"/>
                <DOF axis="Yaxis" lowerLimit="-70" upperLimit="70" gain="0.04"/>
                <DOF axis="Zaxis" lowerLimit="-35" upperLimit="35" gain="0.04"/>
              </DOFS>
            </joint>
            <joint id="headDir"/>
            <joint id="headEnd"/>
          </joints>
        </jointGroup>
        <jointGroup id="shoulders">
          <joints>
            <joint id="lclavicle"/>
            <joint id="rclavicle"/>
          </joints>
        </jointGroup>
        <jointGroup id="spine">
          <joints>
            <joint id="spine1">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-10" upperLimit="15" gain="0.02"/>
                <DOF axis="Yaxis" lowerLimit="-15" upperLimit="15" gain="0.1"/>
                <DOF axis="Zaxis" lowerLimit="-10" upperLimit="10" gain="0.02"/>
              </DOFS>
            </joint>
            <joint id="spine2">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-10" upperLimit="15" gain="0.02"/>
                <DOF axis="Yaxis" lowerLimit="-15" upperLimit="15" gain="0.1"/>
                <DOF axis="Zaxis" lowerLimit="-10" upperLimit="10" gain="0.02"/>
              </DOFS>
            </joint>
            <joint id="spine3">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-10" upperLimit="15" gain="0.02"/>
                <DOF axis="Yaxis" lowerLimit="-15" upperLimit="15" gain="0.1"/>
                <DOF axis="Zaxis" lowerLimit="-10" upperLimit="10" gain="0.02"/>
              </DOFS>
            </joint>
            <joint id="spine4">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-10" upperLimit="15" gain="0.02"/>
                <DOF axis="Yaxis" lowerLimit="-15" upperLimit="15" gain="0.1"/>
                <DOF axis="Zaxis" lowerLimit="-10" upperLimit="10" gain="0.02"/>
              </DOFS>
            </joint>
          </joints>
        </jointGroup>
        <jointGroup id="upperBodyNoArms">
          <joints>
            <joint id="spine1"/>
            <joint id="spine2"/>
            <joint id="spine3"/>
            <joint id="spine4"/>
          </joints>
        </jointGroup>
        <jointGroup id="lhand" sym="left">
          <joints>
            <joint id="1Cp.Left"/>
            <joint id="1Mcp.Left"/>
            <joint id="1Prox.Left"/>
            <joint id="1Dist.Left"/>
            <joint id="2Cp.Left"/>
            <joint id="2Mcp.Left"/>
            <joint id="2Prox.Left"/>
            <joint id="2Dist.Left"/>
            <joint id="3Cp.Left"/>
            <joint id="3Mcp.Left"/>
            <joint id="3Prox.Left"/>
            <joint id="3Dist.Left"/>
            <joint id="4Cp.Left"/>
            <joint id="4Mcp.Left"/>
            <joint id="4Prox.Left"/>
            <joint id="4Dist.Left"/>
            <joint id="5Cp.Left"/>
            <joint id="5Mcp.Left"/>
            <joint id="5Prox.Left"/>
            <joint id="5Dist.Left"/>
          </joints>
        </jointGroup>
        <jointGroup id="rhand" sym="right">
          <joints>
            <joint id="1Cp.Right"/>
            <joint id="1Mcp.Right"/>
            <joint id="1Prox.Right"/>
            <joint id="1Dist.Right"/>
            <joint id="2Cp.Right"/>
            <joint id="2Mcp.Right"/>
            <joint id="2Prox.Right"/>
            <joint id="2Dist.Right"/>
            <joint id="3Cp.Right"/>
            <joint id="3Mcp.Right"/>
            <joint id="3Prox.Right"/>
            <joint id="3Dist.Right"/>
            <joint id="4Cp.Right"/>
            <joint id="4Mcp.Right"/>
            <joint id="4Prox.Right"/>
            <joint id="4Dist.Right"/>
            <joint id="5Cp.Right"/>
            <joint id="5Mcp.Right"/>
            <joint id="5Prox.Right"/>
            <joint id="5Dist.Right"/>
          </joints>
        </jointGroup>
        <jointGroup id="rarm" sym="right">
          <joints>
            <joint id="rclavicle">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-10" upperLimit="30" gain="0.05"/>
                <DOF axis="Yaxis" lowerLimit="-5" upperLimit="5" gain="0.02"/>
                <DOF axis="Zaxis" lowerLimit="-15" upperLimit="15" gain="0.05"/>
              </DOFS>
            </joint>
            <joint id="rhumerus">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-30" upperLimit="170" gain="0.05"/>
                <DOF axis="Yaxis" lowerLimit="-90" upperLimit="90" gain="0.05"/>
                <DOF axis="Zaxis" lowerLimit="-50" upperLimit="170" gain="0.05"/>
              </DOFS>
            </joint>
            <joint id="rradius">
              <DOFS>
                <DOF axis="Yaxis" lowerLimit="-80" upperLimit="80" gain="0.1"/>
                <DOF axis="Zaxis" lowerLimit="-8" upperLimit="150" gain="0.08"/>
              </DOFS>
            </joint>
            <joint id="rhand">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-70" upperLimit="70" gain="1.0"/>
                <DOF axis="Yaxis" lowerLimit="-30" upperLimit="30" gain="1.0"/>
                <DOF axis="Zaxis" lowerLimit="-30" upperLimit="30" gain="1.0"/>
              </DOFS>
            </joint>
          </joints>
        </jointGroup>
        <jointGroup id="larm" sym="left">
          <joints>
            <joint id="lclavicle">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-10" upperLimit="30" gain="0.05"/>
                <DOF axis="Yaxis" lowerLimit="-5" upperLimit="5" gain="0.02"/>
                <DOF axis="Zaxis" lowerLimit="-15" upperLimit="15" gain="0.05"/>
              </DOFS>
            </joint>
            <joint id="lhumerus">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-30" upperLimit="170" gain="0.05"/>
                <DOF axis="Yaxis" lowerLimit="-90" upperLimit="90" gain="0.05"/>
                <DOF axis="Zaxis" lowerLimit="-170" upperLimit="50" gain="0.05"/>
              </DOFS>
            </joint>
            <joint id="lradius">
              <DOFS>
                <DOF axis="Yaxis" lowerLimit="-80" upperLimit="80" gain="0.1"/>
                <DOF axis="Zaxis" lowerLimit="-150" upperLimit="8" gain="0.08"/>
              </DOFS>
            </joint>
            <joint id="lhand">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-70" upperLimit="70" gain="1.0"/>
                <DOF axis="Yaxis" lowerLimit="-30" upperLimit="30" gain="1.0"/>
                <DOF axis="Zaxis" lowerLimit="-30" upperLimit="30" gain="1.0"/>
              </DOFS>
            </joint>
          </joints>
        </jointGroup>
        <jointGroup id="lleg" sym="left" embr:solver="analytic-leg">
          <joints>
            <joint id="femur.Left">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-25" upperLimit="45" gain="0.05"/>
                <DOF axis="Yaxis" lowerLimit="-40" upperLimit="40" gain="0.05"/>
                <DOF axis="Zaxis" lowerLimit="-120" upperLimit="30" gain="0.05"/>
              </DOFS>
            </joint>
            <joint id="tibia.Left">
              <DOFS>
                <DOF axis="Yaxis" lowerLimit="-10" upperLimit="10" gain="0.05"/>
                <DOF axis="Zaxis" lowerLimit="-2" upperLimit="150" gain="0.05"/>
              </DOFS>
            </joint>
            <joint id="foot.Left">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-20" upperLimit="20" gain="0.5"/>
                <DOF axis="Yaxis" lowerLimit="-15" upperLimit="15" gain="0.5"/>
                <DOF axis="Zaxis" lowerLimit="-45" upperLimit="30" gain="0.5"/>
              </DOFS>
            </joint>
          </joints>
        </jointGroup>
        <jointGroup id="rleg" sym="right" embr:solver="analytic-leg">
          <joints>
            <joint id="femur.Right">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-25" upperLimit="45" gain="0.05"/>
                <DOF axis="Yaxis" lowerLimit="-40" upperLimit="40" gain="0.05"/>
                <DOF axis="Zaxis" lowerLimit="-30" upperLimit="120" gain="0.05"/>
              </DOFS>
            </joint>
            <joint id="tibia.Right">
              <DOFS>
                <DOF axis="Yaxis" lowerLimit="-10" upperLimit="10" gain="0.05"/>
                <DOF axis="Zaxis" lowerLimit="-150" upperLimit="2" gain="0.05"/>
              </DOFS>
            </joint>
            <joint id="foot.Right">
              <DOFS>
                <DOF axis="Xaxis" lowerLimit="-20" upperLimit="20" gain="0.5"/>
                <DOF axis="Yaxis" lowerLimit="-15" upperLimit="15" gain="0.5"/>
                <DOF axis="Zaxis" lowerLimit="-30" upperLimit="45" gain="0.5"/>
              </DOFS>
            </joint>
          </joints>
        </jointGroup>
      </jointGroups>
      <kinematicProperties>
        <HALStructure ref="rarm"/>
        <HALStructure ref="larm"/>
        <iterativeIKStructure ref="spine"/>
        <swivel ref="rarm"/>
        <swivel ref="larm"/>
      </kinematicProperties>
    </kinematics>
    <embr:morph name="ExpSmileClosed" min="0" max="1.51">
      <embr:mix morph="mouthSmileLeft" weight="0.85"/>
      <embr:mix morph="mouthSmileRight" weight="0.85"/>
      <embr:mix morph="cheekSquintLeft" weight="0.4"/>
      <embr:mix morph="cheekSquintRight" weight="0.4"/>
      <embr:mix morph="eyeSquintLeft" weight="0.15"/>
      <embr:mix morph="eyeSquintRight" weight="0.15"/>
    </embr:morph>
    <embr:morph name="ExpSmileOpen" min="0" max="1.51">
      <embr:mix morph="mouthSmileLeft" weight="0.9"/>
      <embr:mix morph="mouthSmileRight" weight="0.9"/>
      <embr:mix morph="jawOpen" weight="0.25"/>
      <embr:mix morph="mouthUpperUpLeft" weight="0.3"/>
      <embr:mix morph="mouthUpperUpRight" weight="0.3"/>
      <embr:mix morph="cheekSquintLeft" weight="0.45"/>
      <embr:mix morph="cheekSquintRight" weight="0.45"/>
      <embr:mix morph="eyeSquintLeft" weight="0.2"/>
      <embr:mix morph="eyeSquintRight" weight="0.2"/>
    </embr:morph>
    <embr:morph name="ExpAnger" min="0" max="1.51">
      <embr:mix morph="browDownLeft" weight="1.0"/>
      <embr:mix morph="browDownRight" weight="1.0"/>
      <embr:mix morph="eyeSquintLeft" weight="0.4"/>
      <embr:mix morph="eyeSquintRight" weight="0.4"/>
      <embr:mix morph="noseSneerLeft" weight="0.5"/>
      <embr:mix morph="noseSneerRight" weight="0.5"/>
      <embr:mix morph="mouthFrownLeft" weight="0.4"/>
      <embr:mix morph="mouthFrownRight" weight="0.4"/>
      <embr:mix morph="mouthPressLeft" weight="0.35"/>
      <embr:mix morph="mouthPressRight" weight="0.35"/>
    </embr:morph>
    <embr:morph name="ExpDisgust" min="0" max="1.51">
      <embr:mix morph="noseSneerLeft" weight="0.9"/>
      <embr:mix morph="noseSneerRight" weight="0.9"/>
      <embr:mix morph="mouthUpperUpLeft" weight="0.6"/>
      <embr:mix morph="mouthUpperUpRight" weight="0.6"/>
      <embr:mix morph="browDownLeft" weight="0.5"/>
      <embr:mix morph="browDownRight" weight="0.5"/>
      <embr:mix morph="mouthFrownLeft" weight="0.3"/>
      <embr:mix morph="mouthFrownRight" weight="0.3"/>
      <embr:mix morph="cheekSquintLeft" weight="0.3"/>
      <embr:mix morph="cheekSquintRight" weight="0.3"/>
    </embr:morph>
    <embr:morph name="ExpFear" min="0" max="1.51">
      <embr:mix morph="browInnerUp" weight="1.0"/>
      <embr:mix morph="browOuterUpLeft" weight="0.4"/>
      <embr:mix morph="browOuterUpRight" weight="0.4"/>
      <embr:mix morph="eyeWideLeft" weight="0.8"/>
      <embr:mix morph="eyeWideRight" weight="0.8"/>
      <embr:mix morph="mouthStretchLeft" weight="0.6"/>
      <embr:mix morph="mouthStretchRight" weight="0.6"/>
      <embr:mix morph="jawOpen" weight="0.15"/>
    </embr:morph>
    <embr:morph name="ExpSad" min="0" max="1.51">
      <embr:mix morph="browInnerUp" weight="0.85"/>
      <embr:mix morph="mouthFrownLeft" weight="0.7"/>
      <embr:mix morph="mouthFrownRight" weight="0.7"/>
      <embr:mix morph="mouthShrugLower" weight="0.3"/>
      <embr:mix morph="mouthPressLeft" weight="0.2"/>
      <embr:mix morph="mouthPressRight" weight="0.2"/>
      <embr:mix morph="eyeSquintLeft" weight="0.1"/>
      <embr:mix morph="eyeSquintRight" weight="0.1"/>
    </embr:morph>
    <embr:morph name="ExpSurprise" min="0" max="1.51">
      <embr:mix morph="browInnerUp" weight="0.8"/>
      <embr:mix morph="browOuterUpLeft" weight="0.9"/>
      <embr:mix morph="browOuterUpRight" weight="0.9"/>
      <embr:mix morph="eyeWideLeft" weight="0.9"/>
      <embr:mix morph="eyeWideRight" weight="0.9"/>
      <embr:mix morph="jawOpen" weight="0.45"/>
    </embr:morph>
    <embr:morph name="ModBlinkLeft" min="0" max="1.51">
      <embr:mix morph="eyeBlinkLeft" weight="1.0"/>
    </embr:morph>
    <embr:morph name="ModBlinkRight" min="0" max="1.51">
      <embr:mix morph="eyeBlinkRight" weight="1.0"/>
    </embr:morph>
    <embr:morph name="ModEyeSquintLeft" min="0" max="1.51">
      <embr:mix morph="eyeSquintLeft" weight="1.0"/>
    </embr:morph>
    <embr:morph name="ModEyeSquintRight" min="0" max="1.51">
      <embr:mix morph="eyeSquintRight" weight="1.0"/>
    </embr:morph>
    <embr:morph name="ModBrowUpLeft" min="0" max="1.51">
      <embr:mix morph="browOuterUpLeft" weight="0.8"/>
      <embr:mix morph="eyebrows-left-inner-up" weight="0.6"/>
    </embr:morph>
    <embr:morph name="ModBrowUpRight" min="0" max="1.51">
      <embr:mix morph="browOuterUpRight" weight="0.8"/>
      <embr:mix morph="eyebrows-right-inner-up" weight="0.6"/>
    </embr:morph>
    <embr:morph name="ModBrowDownLeft" min="0" max="1.51">
      <embr:mix morph="browDownLeft" weight="1.0"/>
    </embr:morph>
    <embr:morph name="ModBrowDownRight" min="0" max="1.51">
      <embr:mix morph="browDownRight" weight="1.0"/>
    </embr:morph>
    <embr:morph name="ModBrowInLeft" min="0" max="1.51">
      <embr:mix morph="browDownLeft" weight="0.5"/>
      <embr:mix morph="eyebrows-left-down" weight="0.4"/>
      <embr:mix morph="noseSneerLeft" weight="0.1"/>
    </embr:morph>
    <embr:morph name="ModBrowInRight" min="0" max="1.51">
      <embr:mix morph="browDownRight" weight="0.5"/>
      <embr:mix morph="eyebrows-right-down" weight="0.4"/>
      <embr:mix morph="noseSneerRight" weight="0.1"/>
    </embr:morph>
    <embr:morph name="ModLookDown" min="0" max="1.51">
      <embr:mix morph="eyeLookDownLeft" weight="1.0"/>
      <embr:mix morph="eyeLookDownRight" weight="1.0"/>
    </embr:morph>
    <embr:morph name="ModLookUp" min="0" max="1.51">
      <embr:mix morph="eyeLookUpLeft" weight="1.0"/>
      <embr:mix morph="eyeLookUpRight" weight="1.0"/>
    </embr:morph>
    <embr:morph name="ModLookLeft" min="0" max="1.51">
      <embr:mix morph="eyeLookOutLeft" weight="1.0"/>
      <embr:mix morph="eyeLookInRight" weight="1.0"/>
    </embr:morph>
    <embr:morph name="ModLookRight" min="0" max="1.51">
      <embr:mix morph="eyeLookInLeft" weight="1.0"/>
      <embr:mix morph="eyeLookOutRight" weight="1.0"/>
    </embr:morph>
    <embr:morph name="Phonaah" min="0" max="1.51">
      <embr:mix morph="jawOpen" weight="0.6"/>
      <embr:mix morph="mouthLowerDownLeft" weight="0.2"/>
      <embr:mix morph="mouthLowerDownRight" weight="0.2"/>
    </embr:morph>
    <embr:morph name="Phonbigaah" min="0" max="1.51">
      <embr:mix morph="jawOpen" weight="0.85"/>
      <embr:mix morph="mouthStretchLeft" weight="0.2"/>
      <embr:mix morph="mouthStretchRight" weight="0.2"/>
      <embr:mix morph="mouthLowerDownLeft" weight="0.3"/>
      <embr:mix morph="mouthLowerDownRight" weight="0.3"/>
    </embr:morph>
    <embr:morph name="PhonB,M,P" min="0" max="1.51">
      <embr:mix morph="mouthClose" weight="0.4"/>
      <embr:mix morph="mouthPressLeft" weight="0.4"/>
      <embr:mix morph="mouthPressRight" weight="0.4"/>
    </embr:morph>
    <embr:morph name="Phonch,J,sh" min="0" max="1.51">
      <embr:mix morph="mouthFunnel" weight="0.5"/>
      <embr:mix morph="jawOpen" weight="0.2"/>
      <embr:mix morph="mouthUpperUpLeft" weight="0.1"/>
      <embr:mix morph="mouthUpperUpRight" weight="0.1"/>
    </embr:morph>
    <embr:morph name="PhonD,S,T" min="0" max="1.51">
      <embr:mix morph="jawOpen" weight="0.15"/>
      <embr:mix morph="mouthStretchLeft" weight="0.25"/>
      <embr:mix morph="mouthStretchRight" weight="0.25"/>
    </embr:morph>
    <embr:morph name="Phonee" min="0" max="1.51">
      <embr:mix morph="jawOpen" weight="0.2"/>
      <embr:mix morph="mouthStretchLeft" weight="0.45"/>
      <embr:mix morph="mouthStretchRight" weight="0.45"/>
      <embr:mix morph="mouthSmileLeft" weight="0.2"/>
      <embr:mix morph="mouthSmileRight" weight="0.2"/>
    </embr:morph>
    <embr:morph name="Phoneh" min="0" max="1.51">
      <embr:mix morph="jawOpen" weight="0.3"/>
      <embr:mix morph="mouthStretchLeft" weight="0.3"/>
      <embr:mix morph="mouthStretchRight" weight="0.3"/>
    </embr:morph>
    <embr:morph name="PhonF,V" min="0" max="1.51">
      <embr:mix morph="mouthRollLower" weight="0.6"/>
      <embr:mix morph="mouthUpperUpLeft" weight="0.2"/>
      <embr:mix morph="mouthUpperUpRight" weight="0.2"/>
      <embr:mix morph="jawOpen" weight="0.1"/>
    </embr:morph>
    <embr:morph name="Phoni" min="0" max="1.51">
      <embr:mix morph="jawOpen" weight="0.2"/>
      <embr:mix morph="mouthStretchLeft" weight="0.4"/>
      <embr:mix morph="mouthStretchRight" weight="0.4"/>
    </embr:morph>
    <embr:morph name="PhonK" min="0" max="1.51">
      <embr:mix morph="jawOpen" weight="0.25"/>
      <embr:mix morph="mouthStretchLeft" weight="0.1"/>
      <embr:mix morph="mouthStretchRight" weight="0.1"/>
    </embr:morph>
    <embr:morph name="PhonN" min="0" max="1.51">
      <embr:mix morph="jawOpen" weight="0.2"/>
      <embr:mix morph="mouthStretchLeft" weight="0.1"/>
      <embr:mix morph="mouthStretchRight" weight="0.1"/>
    </embr:morph>
    <embr:morph name="Phonoh" min="0" max="1.51">
      <embr:mix morph="jawOpen" weight="0.4"/>
      <embr:mix morph="mouthFunnel" weight="0.6"/>
    </embr:morph>
    <embr:morph name="Phonooh,Q" min="0" max="1.51">
      <embr:mix morph="mouthPucker" weight="0.8"/>
      <embr:mix morph="jawOpen" weight="0.15"/>
    </embr:morph>
    <embr:morph name="PhonR" min="0" max="1.51">
      <embr:mix morph="mouthPucker" weight="0.4"/>
      <embr:mix morph="jawOpen" weight="0.2"/>
    </embr:morph>
    <embr:morph name="Phonth" min="0" max="1.51">
      <embr:mix morph="tongueOut" weight="0.3"/>
      <embr:mix morph="jawOpen" weight="0.15"/>
    </embr:morph>
    <embr:morph name="PhonW" min="0" max="1.51">
      <embr:mix morph="mouthPucker" weight="0.9"/>
      <embr:mix morph="mouthFunnel" weight="0.3"/>
      <embr:mix morph="jawOpen" weight="0.1"/>
    </embr:morph>
    <embr:morph name="inspire" min="0" max="1.51"><embr:mix morph="inspire" weight="1"/></embr:morph>
    <shaders>
      <shaderParameters>
        <shaderParameter name="blushing" initialValue="0.0" embr:min="0" embr:max="1" embr:region="cheeks"/>
        <shaderParameter name="paling" initialValue="0.0" embr:min="0" embr:max="1" embr:region="face"/>
      </shaderParameters>
    </shaders>
    <behaviors>
      <autonomousParameters>
        <autonomousParameter name="breathingFrequency" initialValue="0.35"/>
        <autonomousParameter name="breathingAmplitude" initialValue="0.1"/>
        <autonomousParameter name="blinkIntensity" initialValue="1.0"/>
        <autonomousParameter name="blinkProbability" initialValue="4000.0"/>
        <autonomousParameter name="idleIntensity" initialValue="1.0"/>
        <autonomousParameter name="startleIntensity" initialValue="1.0"/>
      </autonomousParameters>
      <!-- event-based: a startle when the event 'startle' fires (Engine.trigger, a FEEDBACK_ID) -->
      <autonomousBehavior name="startle" type="event" frequency="startle" embr:duration="1200">
        <actuatorMorphAnimation value="startleIntensity">
          <morphKey name="ExpSurprise" relativeKey="0.0" value="0.0"/>
          <morphKey name="ExpSurprise" relativeKey="0.1" value="1.0"/>
          <morphKey name="ExpSurprise" relativeKey="0.45" value="0.7"/>
          <morphKey name="ExpSurprise" relativeKey="1.0" value="0.0"/>
          <morphKey name="inspire" relativeKey="0.0" value="0.0"/>
          <morphKey name="inspire" relativeKey="0.15" value="0.8"/>
          <morphKey name="inspire" relativeKey="1.0" value="0.0"/>
        </actuatorMorphAnimation>
      </autonomousBehavior>
    </behaviors>
    <embr:compound name="breathing">
      <embr:sequential><embr:clip name="inspire"/><embr:reverse><embr:clip name="inspire"/></embr:reverse></embr:sequential>
    </embr:compound>
    <embr:setting name="spatial_scale" value="0.8"/>
  </character>
</characters>
