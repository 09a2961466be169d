<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="VibrationMotor" guid="{7a0a2de0-3be6-b7e4-3ee7-1ced525f1218}" description="DC vibration micro-motor with an eccentric mass (eq 6), applying the force and moment of eq (2) to the platform" author="microrobot developers" version="0.1.0" license="MIT OR Apache-2.0" generationTool="microrobot fmi-export 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="VibrationMotor" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="A">
      <BaseUnit A="1"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="N.m/A">
      <BaseUnit kg="1" m="2" s="-2" A="-1"/>
    </Unit>
    <Unit name="Ohm">
      <BaseUnit kg="1" m="2" s="-3" A="-2"/>
    </Unit>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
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
  <DefaultExperiment startTime="0" stopTime="0.2" stepSize="0.00001"/>
  <ModelVariables>
    <ScalarVariable name="k_T" valueReference="0" description="Torque constant k_T (eq 6)" causality="parameter" variability="fixed">
      <Real unit="N.m/A" start="0.0008"/>
    </ScalarVariable>
    <ScalarVariable name="R" valueReference="1" description="Armature resistance R (eq 6)" causality="parameter" variability="fixed">
      <Real unit="Ohm" start="12.0"/>
    </ScalarVariable>
    <ScalarVariable name="J" valueReference="2" description="Inertia J of rotor plus eccentric (eq 6)" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="1.2e-9"/>
    </ScalarVariable>
    <ScalarVariable name="c" valueReference="3" description="Coulomb friction torque c (eq 6)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="1e-5"/>
    </ScalarVariable>
    <ScalarVariable name="b" valueReference="4" description="Viscous friction b (eq 6)" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="2e-9"/>
    </ScalarVariable>
    <ScalarVariable name="m" valueReference="5" description="Eccentric point mass m (eqs 2, 6)" causality="parameter" variability="fixed">
      <Real unit="kg" start="0.00021"/>
    </ScalarVariable>
    <ScalarVariable name="r" valueReference="6" description="Eccentricity r of the mass (eqs 2, 6)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.00177"/>
    </ScalarVariable>
    <ScalarVariable name="phi" valueReference="7" description="Angle phi of the motor's position vector in eq (2): +pi/2 for motor D, -pi/2 for motor E" causality="parameter" variability="fixed">
      <Real unit="rad" start="1.5707963267948966"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="8" description="Acceleration of gravity g" causality="parameter" variability="fixed">
      <Real unit="m/s2" start="9.81"/>
    </ScalarVariable>
    <ScalarVariable name="theta_start" valueReference="9" description="Initial eccentric angle from the downward vertical" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="omega_start" valueReference="10" description="Initial rotor speed" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="solver_step" valueReference="11" description="Longest internal RK4 step inside each doStep" causality="parameter" variability="fixed">
      <Real unit="s" start="1e-5"/>
    </ScalarVariable>
    <ScalarVariable name="V_s" valueReference="12" description="Supply voltage V_s (eq 6)" causality="input" variability="continuous">
      <Real unit="V" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="theta" valueReference="13" description="Eccentric angle theta from the downward vertical" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="omega" valueReference="14" description="Rotor speed omega = dtheta/dt" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="f_x" valueReference="15" description="Force on the platform along body x, eq (2) f_x = -m r omega^2 sin(phi) sin(theta)" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="f_z" valueReference="16" description="Force on the platform along body z, eq (2) f_z = -m g - m r omega^2 cos(theta)" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="n_y" valueReference="17" description="Moment on the platform about body y, eq (2) n_y = -m g r sin(phi) sin(theta)" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="current" valueReference="18" description="Armature current (V_s - k_T omega)/R" causality="output" variability="continuous">
      <Real unit="A"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies="13"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="14" dependencies="1 2 3 4 5 6 7 8 9 10 11 12"/>
      <Unknown index="15" dependencies="1 2 3 4 5 6 7 8 9 10 11 12"/>
      <Unknown index="16" dependencies="1 2 3 4 5 6 7 8 9 10 11 12"/>
      <Unknown index="17" dependencies="1 2 3 4 5 6 7 8 9 10 11 12"/>
      <Unknown index="18" dependencies="1 2 3 4 5 6 7 8 9 10 11 12"/>
      <Unknown index="19" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
