<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Sequence>
      <AlwaysSuccess>
    </Sequence>
  </BehaviorTree>
</root>
