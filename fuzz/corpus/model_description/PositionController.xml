<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="PositionController" guid="{9b247920-7e3d-97a9-c626-ed0bad3bb231}" description="Robot position controller: eq (11) as P/PI on the two motor speed references, with feed-forward from the open-loop map" author="microrobot developers" version="0.1.0" license="MIT OR Apache-2.0" generationTool="microrobot fmi-export 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="PositionController" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="rad/(s.m)">
      <BaseUnit m="-1" s="-1" rad="1"/>
    </Unit>
    <Unit name="rad/(s2.m)">
      <BaseUnit m="-1" s="-2" rad="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model events such as a leg lifting off or a rotor sticking"/>
    <Category name="logStatusWarning" description="Messages that come with status fmi2Warning"/>
    <Category name="logStatusError" description="Messages that come with status fmi2Error"/>
    <Category name="logStatusFatal" description="Messages that come with status fmi2Fatal"/>
    <Category name="logAll" description="Every message, including each call into the FMU"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.00001"/>
  <ModelVariables>
    <ScalarVariable name="k_x" valueReference="0" description="Gain k_x of e_x on both speed magnitudes (eq 11)" causality="parameter" variability="fixed">
      <Real unit="rad/(s.m)" start="15000000.0"/>
    </ScalarVariable>
    <ScalarVariable name="k_ix" valueReference="1" description="Integral gain on e_x (0 = the paper's P law)" causality="parameter" variability="fixed">
      <Real unit="rad/(s2.m)" start="100000000.0"/>
    </ScalarVariable>
    <ScalarVariable name="k_theta_d_pos" valueReference="2" description="Gain k_theta_d of e_theta on |omega_d| when e_theta &gt;= 0 (eq 11), per rad" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="200000.0"/>
    </ScalarVariable>
    <ScalarVariable name="k_theta_d_neg" valueReference="3" description="Gain k_theta_d of e_theta on |omega_d| when e_theta &lt; 0 (eq 11), per rad" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="200000.0"/>
    </ScalarVariable>
    <ScalarVariable name="k_theta_e_pos" valueReference="4" description="Gain k_theta_e of e_theta on |omega_e| when e_theta &gt;= 0 (eq 11), per rad" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="200000.0"/>
    </ScalarVariable>
    <ScalarVariable name="k_theta_e_neg" valueReference="5" description="Gain k_theta_e of e_theta on |omega_e| when e_theta &lt; 0 (eq 11), per rad" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="200000.0"/>
    </ScalarVariable>
    <ScalarVariable name="offset" valueReference="6" description="Constant speed offset |omega_d| - |omega_e| that keeps the asynchronous (beat) regime" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="230.0"/>
    </ScalarVariable>
    <ScalarVariable name="omega_min" valueReference="7" description="Lower limit of each speed magnitude" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="omega_max" valueReference="8" description="Upper limit of each speed magnitude" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="1250.0"/>
    </ScalarVariable>
    <ScalarVariable name="spin_sign_d" valueReference="9" description="Spin sign of motor D (+1 or -1)" causality="parameter" variability="fixed">
      <Real unit="1" start="-1.0"/>
    </ScalarVariable>
    <ScalarVariable name="spin_sign_e" valueReference="10" description="Spin sign of motor E (+1 or -1)" causality="parameter" variability="fixed">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="feedforward_table" valueReference="11" description="Feed-forward map (CSV omega_rad_per_s,velocity_m_per_s): a file in the FMU's resources folder, or an absolute path" causality="parameter" variability="fixed">
      <String start="feedforward.csv"/>
    </ScalarVariable>
    <ScalarVariable name="x" valueReference="12" description="Platform x in the inertial frame" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="13" description="Platform y in the inertial frame" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="theta" valueReference="14" description="Platform angle theta" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="x_des" valueReference="15" description="Desired position along body x" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="v_des" valueReference="16" description="Desired velocity along body x (selects the feed-forward speed)" causality="input" variability="continuous">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="theta_des" valueReference="17" description="Desired angle" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="omega_ref_d" valueReference="18" description="Speed reference of motor D" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="omega_ref_e" valueReference="19" description="Speed reference of motor E" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="e_x" valueReference="20" description="e_x = x_des - (x cos(theta) + y sin(theta)): error along the body x axis" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="e_theta" valueReference="21" description="e_theta = theta_des - theta" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="omega_ff" valueReference="22" description="Feed-forward speed magnitude for v_des from the map" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="19" dependencies="13 14 15 16 17 18"/>
      <Unknown index="20" dependencies="13 14 15 16 17 18"/>
      <Unknown index="21" dependencies="13 14 15 16"/>
      <Unknown index="22" dependencies="15 18"/>
      <Unknown index="23" dependencies="17"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="19" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="20" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="21" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16"/>
      <Unknown index="22" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 15 18"/>
      <Unknown index="23" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 17"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
