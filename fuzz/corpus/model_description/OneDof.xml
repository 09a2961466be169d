<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="OneDof" guid="{575c5bff-15ae-4fea-5c57-6e06c39751e1}" description="The paper's 1-dof example (Figs. 1-2): a block with one rotating eccentric, Coulomb stick-slip friction" author="microrobot developers" version="0.1.0" license="MIT OR Apache-2.0" generationTool="microrobot fmi-export 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="OneDof" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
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
  <DefaultExperiment startTime="0" stopTime="0.1" stepSize="0.00001"/>
  <ModelVariables>
    <ScalarVariable name="M" valueReference="0" description="Block mass M without the eccentric" causality="parameter" variability="fixed">
      <Real unit="kg" start="0.06"/>
    </ScalarVariable>
    <ScalarVariable name="m" valueReference="1" description="Eccentric mass m (moves with the block)" causality="parameter" variability="fixed">
      <Real unit="kg" start="0.00021"/>
    </ScalarVariable>
    <ScalarVariable name="mu_s" valueReference="2" description="Static friction coefficient" causality="parameter" variability="fixed">
      <Real unit="1" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="mu_k" valueReference="3" description="Kinetic friction coefficient" causality="parameter" variability="fixed">
      <Real unit="1" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="v_stribeck" valueReference="4" description="Stribeck velocity v_s; 0 = off" causality="parameter" variability="fixed">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="y_start" valueReference="5" description="Initial position" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="solver_step" valueReference="6" description="Longest internal step inside each doStep" causality="parameter" variability="fixed">
      <Real unit="s" start="1e-6"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="7" description="Acceleration of gravity g" causality="parameter" variability="fixed">
      <Real unit="m/s2" start="9.81"/>
    </ScalarVariable>
    <ScalarVariable name="f_x" valueReference="8" description="Motor force along the line (the VibrationMotor's f_x, eq 1-2)" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="f_z" valueReference="9" description="Motor vertical force (the VibrationMotor's f_z, eq 1-2)" causality="input" variability="continuous">
      <Real unit="N" start="-0.0020601"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="10" description="Block position along the line" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="v" valueReference="11" description="Block velocity" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="N" valueReference="12" description="Normal force N = M g - f_z = (M+m) g + m r omega^2 cos(theta)" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F" valueReference="13" description="Friction force on the block" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="stuck" valueReference="14" description="Held by static friction" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="lifted" valueReference="15" description="The normal force would be negative: the block hops" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="11" dependencies="1 2 3 4 5 6 7 8"/>
      <Unknown index="12" dependencies="1 2 3 4 5 6 7 8"/>
      <Unknown index="13" dependencies="1 2 3 4 5 6 7 8"/>
      <Unknown index="14" dependencies="1 2 3 4 5 6 7 8"/>
      <Unknown index="15" dependencies="1 2 3 4 5 6 7 8"/>
      <Unknown index="16" dependencies="1 2 3 4 5 6 7 8"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
