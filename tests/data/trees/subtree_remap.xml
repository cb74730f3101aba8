<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence name="main_seq">
      <SubTree ID="Detect" name="detect" found="{target}" gain="{=}" mode="fast"/>
      <SubTree ID="Approach" name="approach" _autoremap="true"/>
      <Echo name="main_echo" source="{target}" sink="{copy}"/>
    </Sequence>
  </BehaviorTree>

  <BehaviorTree ID="Detect">
    <Sequence name="detect_seq">
      <Echo name="detect_echo" source="{@seed}" sink="{found}"/>
      <Echo name="detect_private" source="{@seed}" sink="{scratch}"/>
      <Echo name="detect_gain" source="{gain}" sink="{gain_seen}"/>
      <Mode name="detect_mode" mode="{mode}"/>
      <SubTree ID="Inner" name="inner" value="{found}"/>
    </Sequence>
  </BehaviorTree>

  <BehaviorTree ID="Inner">
    <Echo name="inner_echo" source="{value}" sink="{@inner_out}"/>
  </BehaviorTree>

  <BehaviorTree ID="Approach">
    <Echo name="approach_echo" source="{target}" sink="{approached}"/>
  </BehaviorTree>
</root>
