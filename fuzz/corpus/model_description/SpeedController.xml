<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="SpeedController" guid="{60246d86-4bc3-4a9f-04ca-14d9cb00d57a}" description="Motor speed controller: inverse dynamics plus PI, eq (10) as corrected in NOTES.md, with saturation and anti-windup" author="microrobot developers" version="0.1.0" license="MIT OR Apache-2.0" generationTool="microrobot fmi-export 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="SpeedController" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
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
    <Unit name="V.s/rad">
      <BaseUnit kg="1" m="2" s="-2" A="-1" rad="-1"/>
    </Unit>
    <Unit name="V/rad">
      <BaseUnit kg="1" m="2" s="-3" A="-1" rad="-1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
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
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model events such as a leg lifting off or a rotor sticking"/>
    <Category name="logStatusWarning" description="Messages that come with status fmi2Warning"/>
    <Category name="logStatusError" description="Messages that come with status fmi2Error"/>
    <Category name="logStatusFatal" description="Messages that come with status fmi2Fatal"/>
    <Category name="logAll" description="Every message, including each call into the FMU"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="0.1" stepSize="0.00001"/>
  <ModelVariables>
    <ScalarVariable name="K_P" valueReference="0" description="Proportional gain K_P of u (eq 10)" causality="parameter" variability="fixed">
      <Real unit="V.s/rad" start="0.0072"/>
    </ScalarVariable>
    <ScalarVariable name="K_I" valueReference="1" description="Integral gain K_I of u (eq 10)" causality="parameter" variability="fixed">
      <Real unit="V/rad" start="0.72"/>
    </ScalarVariable>
    <ScalarVariable name="d" valueReference="2" description="Disturbance d: a systematic error of the inverse dynamics (eq 10)" causality="parameter" variability="fixed">
      <Real unit="V" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="V_max" valueReference="3" description="Supply limit: |V_s| &lt;= V_max, with anti-windup (conditional integration)" causality="parameter" variability="fixed">
      <Real unit="V" start="3.0"/>
    </ScalarVariable>
    <ScalarVariable name="k_T" valueReference="4" description="Controller's model of the torque constant k_T (eq 10)" causality="parameter" variability="fixed">
      <Real unit="N.m/A" start="0.0008"/>
    </ScalarVariable>
    <ScalarVariable name="R" valueReference="5" description="Controller's model of the resistance R (eq 10)" causality="parameter" variability="fixed">
      <Real unit="Ohm" start="12.0"/>
    </ScalarVariable>
    <ScalarVariable name="b" valueReference="6" description="Controller's model of the viscous friction b (eq 10)" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="2e-9"/>
    </ScalarVariable>
    <ScalarVariable name="c" valueReference="7" description="Controller's model of the Coulomb friction c (eq 10)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="1e-5"/>
    </ScalarVariable>
    <ScalarVariable name="m" valueReference="8" description="Controller's model of the eccentric mass m (eq 10)" causality="parameter" variability="fixed">
      <Real unit="kg" start="0.00021"/>
    </ScalarVariable>
    <ScalarVariable name="r" valueReference="9" description="Controller's model of the eccentricity r (eq 10)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.00177"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="10" description="Acceleration of gravity g" causality="parameter" variability="fixed">
      <Real unit="m/s2" start="9.81"/>
    </ScalarVariable>
    <ScalarVariable name="integral_start" valueReference="11" description="Initial value of the integral of (omega_ref - omega)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="omega_ref" valueReference="12" description="Speed reference omega_ref" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="omega" valueReference="13" description="Measured motor speed omega" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="theta" valueReference="14" description="Measured eccentric angle theta (for the gravity term of eq 10)" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="V_s" valueReference="15" description="Motor voltage V_s after saturation (eq 10)" causality="output" variability="continuous">
      <Real unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="V_unsaturated" valueReference="16" description="Voltage eq (10) asks for before saturation" causality="output" variability="continuous">
      <Real unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="saturated" valueReference="17" description="True while |V_s| is held at V_max" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="16" dependencies="13 14 15"/>
      <Unknown index="17" dependencies="13 14 15"/>
      <Unknown index="18" dependencies="13 14 15"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="16" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15"/>
      <Unknown index="17" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15"/>
      <Unknown index="18" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
