<?xml version="1.0"?>
<!-- The tutorial's exercise 2: a search-and-rescue behavior tree in which safety always
     overrides the mission. A ReactiveFallback re-checks the safety branches on every tick, so a
     low battery or strong wind halts the running mission branch at once. -->
<root BTCPP_format="4" main_tree_to_execute="SearchAndRescue">
  <BehaviorTree ID="SearchAndRescue">
    <ReactiveFallback name="safety_first">
      <Sequence name="wind_safety">
        <WindTooStrong/>
        <LandImmediately/>
      </Sequence>
      <Sequence name="battery_safety">
        <BatteryBelow20Percent/>
        <ReturnToBase/>
      </Sequence>
      <Sequence name="mission">
        <PatrolGrid/>
        <HeatSignatureDetected/>
        <ConfirmWithCamera/>
        <DropSupplyPackage/>
        <MarkLocation/>
      </Sequence>
    </ReactiveFallback>
  </BehaviorTree>
</root>
