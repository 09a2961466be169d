<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="TrajectoryGenerator" guid="{0cd64cbe-bbfb-bdb2-4f43-daeb35228a2f}" description="LSPB trajectory (linear segment with parabolic blends) for the body-fixed x, and the desired angle" author="microrobot developers" version="0.1.0" license="MIT OR Apache-2.0" generationTool="microrobot fmi-export 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="TrajectoryGenerator" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model events such as a leg lifting off or a rotor sticking"/>
    <Category name="logStatusWarning" description="Messages that come with status fmi2Warning"/>
    <Category name="logStatusError" description="Messages that come with status fmi2Error"/>
    <Category name="logStatusFatal" description="Messages that come with status fmi2Fatal"/>
    <Category name="logAll" description="Every message, including each call into the FMU"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="q_0" valueReference="0" description="Start position q_0 along body x" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="q_f" valueReference="1" description="Final position q_f along body x" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0001"/>
    </ScalarVariable>
    <ScalarVariable name="t_f" valueReference="2" description="Duration t_f of the move" causality="parameter" variability="fixed">
      <Real unit="s" start="0.9"/>
    </ScalarVariable>
    <ScalarVariable name="v_c" valueReference="3" description="Cruise velocity v_c; feasible for |q_f - q_0|/t_f &lt; |v_c| &lt;= 2 |q_f - q_0|/t_f" causality="parameter" variability="fixed">
      <Real unit="m/s" start="0.00015"/>
    </ScalarVariable>
    <ScalarVariable name="theta_target" valueReference="4" description="Angle the robot is regulated to" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="x_des" valueReference="5" description="Desired position along body x" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="v_des" valueReference="6" description="Desired velocity" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="a_des" valueReference="7" description="Desired acceleration" causality="output" variability="continuous">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="theta_des" valueReference="8" description="Desired angle" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="blend_time" valueReference="9" description="Blend time t_b = (q_0 - q_f + v_c t_f)/v_c" causality="output" variability="continuous">
      <Real unit="s"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="6" dependencies="1 2 3 4 5"/>
      <Unknown index="7" dependencies="1 2 3 4 5"/>
      <Unknown index="8" dependencies="1 2 3 4 5"/>
      <Unknown index="9" dependencies="1 2 3 4 5"/>
      <Unknown index="10" dependencies="1 2 3 4 5"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
