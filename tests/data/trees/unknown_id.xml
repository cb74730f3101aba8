<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Sequence>
      <AlwaysSuccess/>
      <MoveArmHome speed="0.3"/>
    </Sequence>
  </BehaviorTree>
</root>
