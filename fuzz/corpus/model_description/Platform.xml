<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Platform" guid="{6366099c-c9c1-3470-f4eb-d13ffc7b06fb}" description="Planar micro-robot platform on three legs: quasi-static normal forces, lumped deformable base (eqs 4-5), exact Coulomb stick-slip" author="microrobot developers" version="0.1.0" license="MIT OR Apache-2.0" generationTool="microrobot fmi-export 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Platform" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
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
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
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
  <DefaultExperiment startTime="0" stopTime="0.5" stepSize="0.00001"/>
  <ModelVariables>
    <ScalarVariable name="M" valueReference="0" description="Platform mass M without the two eccentric masses" causality="parameter" variability="fixed">
      <Real unit="kg" start="0.12"/>
    </ScalarVariable>
    <ScalarVariable name="c_x" valueReference="1" description="CM x coordinate c_x in the body frame (eq 4)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="c_y" valueReference="2" description="CM y coordinate c_y in the body frame (eq 4)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="l" valueReference="3" description="Side l of the equilateral support triangle (eq 4)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.03"/>
    </ScalarVariable>
    <ScalarVariable name="d" valueReference="4" description="Distance d of each motor axis from the body origin along body y (eq 4)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="h_o" valueReference="5" description="Height h_o of the motor axes above the contact plane" causality="parameter" variability="fixed">
      <Real unit="m" start="0.004"/>
    </ScalarVariable>
    <ScalarVariable name="mu_s" valueReference="6" description="Static friction coefficient at the legs" causality="parameter" variability="fixed">
      <Real unit="1" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="mu_k" valueReference="7" description="Kinetic friction coefficient at the legs" causality="parameter" variability="fixed">
      <Real unit="1" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="v_stribeck" valueReference="8" description="Stribeck velocity v_s; 0 = off, else mu(v) = mu_k + (mu_s - mu_k) exp(-(|v|/v_s)^2)" causality="parameter" variability="fixed">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="k" valueReference="9" description="Stiffness k of each of the three springs of the lumped base (eq 5)" causality="parameter" variability="fixed">
      <Real unit="N/m" start="10000000.0"/>
    </ScalarVariable>
    <ScalarVariable name="zeta" valueReference="10" description="Damping ratio of the dashpot in parallel with each spring" causality="parameter" variability="fixed">
      <Real unit="1" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="m_d" valueReference="11" description="Eccentric mass m_d of motor D (eq 4)" causality="parameter" variability="fixed">
      <Real unit="kg" start="0.00021"/>
    </ScalarVariable>
    <ScalarVariable name="m_e" valueReference="12" description="Eccentric mass m_e of motor E (eq 4)" causality="parameter" variability="fixed">
      <Real unit="kg" start="0.00021"/>
    </ScalarVariable>
    <ScalarVariable name="x_start" valueReference="13" description="Initial x of the body origin, inertial frame" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="y_start" valueReference="14" description="Initial y of the body origin, inertial frame" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="theta_start" valueReference="15" description="Initial rotation about z" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="solver_step" valueReference="16" description="Longest internal step inside each doStep" causality="parameter" variability="fixed">
      <Real unit="s" start="5e-7"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="17" description="Acceleration of gravity g" causality="parameter" variability="fixed">
      <Real unit="m/s2" start="9.81"/>
    </ScalarVariable>
    <ScalarVariable name="f_x_d" valueReference="18" description="Force of motor D along body x (eq 2)" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="f_z_d" valueReference="19" description="Force of motor D along body z (eq 2)" causality="input" variability="continuous">
      <Real unit="N" start="-0.0020601"/>
    </ScalarVariable>
    <ScalarVariable name="n_y_d" valueReference="20" description="Moment of motor D about body y (eq 2)" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="f_x_e" valueReference="21" description="Force of motor E along body x (eq 2)" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="f_z_e" valueReference="22" description="Force of motor E along body z (eq 2)" causality="input" variability="continuous">
      <Real unit="N" start="-0.0020601"/>
    </ScalarVariable>
    <ScalarVariable name="n_y_e" valueReference="23" description="Moment of motor E about body y (eq 2)" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="x" valueReference="24" description="x of the body origin (mean of the three legs), inertial frame" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="25" description="y of the body origin (mean of the three legs), inertial frame" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="theta" valueReference="26" description="Rotation about z: best-fit rotation of the leg triangle" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="v_x" valueReference="27" description="Velocity of the body origin along inertial x" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="v_y" valueReference="28" description="Velocity of the body origin along inertial y" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="omega_z" valueReference="29" description="Rotation rate about z" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="N_1" valueReference="30" description="Normal force at leg 1 (-H/3, -l/2)" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="N_2" valueReference="31" description="Normal force at leg 2 (2H/3, 0)" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="N_3" valueReference="32" description="Normal force at leg 3 (-H/3, +l/2)" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F_1x" valueReference="33" description="Friction force at leg 1, inertial x" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F_1y" valueReference="34" description="Friction force at leg 1, inertial y" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F_2x" valueReference="35" description="Friction force at leg 2, inertial x" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F_2y" valueReference="36" description="Friction force at leg 2, inertial y" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F_3x" valueReference="37" description="Friction force at leg 3, inertial x" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F_3y" valueReference="38" description="Friction force at leg 3, inertial y" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="stuck_1" valueReference="39" description="Leg 1 is held by static friction" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="stuck_2" valueReference="40" description="Leg 2 is held by static friction" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="stuck_3" valueReference="41" description="Leg 3 is held by static friction" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="lifted_1" valueReference="42" description="Leg 1 would need a negative normal force: it has lifted off" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="lifted_2" valueReference="43" description="Leg 2 would need a negative normal force: it has lifted off" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="lifted_3" valueReference="44" description="Leg 3 would need a negative normal force: it has lifted off" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="hopping" valueReference="45" description="At least one leg lifted off during the last step" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="25" dependencies=""/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="27" dependencies=""/>
      <Unknown index="28" dependencies=""/>
      <Unknown index="29" dependencies=""/>
      <Unknown index="30" dependencies=""/>
      <Unknown index="31" dependencies=""/>
      <Unknown index="32" dependencies=""/>
      <Unknown index="33" dependencies=""/>
      <Unknown index="34" dependencies=""/>
      <Unknown index="35" dependencies=""/>
      <Unknown index="36" dependencies=""/>
      <Unknown index="37" dependencies=""/>
      <Unknown index="38" dependencies=""/>
      <Unknown index="39" dependencies=""/>
      <Unknown index="40" dependencies=""/>
      <Unknown index="41" dependencies=""/>
      <Unknown index="42" dependencies=""/>
      <Unknown index="43" dependencies=""/>
      <Unknown index="44" dependencies=""/>
      <Unknown index="45" dependencies=""/>
      <Unknown index="46" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="25" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="26" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="27" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="28" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="29" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="30" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="31" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="32" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="33" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="34" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="35" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="36" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="37" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="38" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="39" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="40" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="41" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="42" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="43" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="44" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="45" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
      <Unknown index="46" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
