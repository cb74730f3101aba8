<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <SubTree ID="A"/>
  </BehaviorTree>
  <BehaviorTree ID="A">
    <Sequence>
      <AlwaysSuccess/>
      <SubTree ID="B"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="B">
    <Fallback>
      <AlwaysFailure/>
      <SubTree ID="A"/>
    </Fallback>
  </BehaviorTree>
</root>
