<?xml version="1.0" encoding="UTF-8"?>
<!--
  Search - Approach - Grasp (paper Sec. III), BehaviorTree.CPP v4 format, loaded onto py_trees by
  sag_app.tree.loader. Ticked every 20 ms of simulation time.

  DRAFT: the leaf IDs and ports below are the contract for the mission leaves (registered in
  sag_app.mission.registry.build_registry); change both together.

  Reactivity: Approach and Grasp (before the open-loop reach) are ReactiveSequences guarded by
  ObjectDetected with a short re-acquire grace; losing the object fails the phase, and the
  outer RetryUntilSuccessful starts over from Search.
-->
<root BTCPP_format="4" main_tree_to_execute="SAG">
  <BehaviorTree ID="SAG">
    <Sequence name="sag">
      <RetryUntilSuccessful name="until_grasped" num_attempts="-1">
        <Sequence name="search_approach_grasp">
          <SubTree ID="Search" name="Search" target="{object}"/>
          <SubTree ID="Approach" name="Approach" target="{object}"/>
          <SubTree ID="Grasp" name="Grasp" target="{object}"/>
        </Sequence>
      </RetryUntilSuccessful>
      <ArmPosture name="carry_posture" posture="carry"/>
    </Sequence>
  </BehaviorTree>

  <!-- III-A: arm home; wrist along its circle to A, end-effector backward scan; the same at B;
       nothing found: home, turn the base 180 deg, start again. Detection pre-empts it all. -->
  <BehaviorTree ID="Search">
    <ReactiveFallback name="search">
      <ObjectDetected name="object_found" target="{target}" grace_msec="0"/>
      <RetryUntilSuccessful name="scan_forever" num_attempts="-1">
        <ForceFailure name="scan_again">
          <Sequence name="scan">
            <ArmPosture name="arm_home" posture="home"/>
            <WristArc name="wrist_to_A" to="A"/>
            <EndEffectorScan name="scan_at_A" at="A"/>
            <WristArc name="wrist_to_B" to="B"/>
            <EndEffectorScan name="scan_at_B" at="B"/>
            <ArmPosture name="arm_home_again" posture="home"/>
            <TurnBase name="turn_around" angle_deg="180"/>
          </Sequence>
        </ForceFailure>
      </RetryUntilSuccessful>
    </ReactiveFallback>
  </BehaviorTree>

  <!-- III-B: wrist to the intersection of its circle with base->object (A or B on the forbidden
       arc); align the base heading while IBVS keeps the object in view; walk until 0.7 m. -->
  <BehaviorTree ID="Approach">
    <ReactiveSequence name="approach">
      <ObjectDetected name="object_in_view" target="{target}" grace_msec="500"/>
      <Sequence name="approach_steps">
        <WristToSearchCircle name="wrist_toward_object" target="{target}"/>
        <AlignHeading name="align_heading" target="{target}" tolerance_deg="5"/>
        <WalkToObject name="walk_to_object" target="{target}" distance_m="0.7"/>
      </Sequence>
    </ReactiveSequence>
  </BehaviorTree>

  <!-- III-C: wrist at the object's height and closer in; walk the object into the workspace;
       pitch the base (eq. 14); then, vision off, reach open loop, close, level the base. -->
  <BehaviorTree ID="Grasp">
    <Sequence name="grasp">
      <ReactiveSequence name="grasp_servo">
        <ObjectDetected name="object_still_in_view" target="{target}" grace_msec="500"/>
        <Sequence name="grasp_prepare">
          <Gripper name="open_gripper" opening_m="0.085"/>
          <WristToObjectHeight name="wrist_to_object_height" target="{target}"/>
          <WalkIntoWorkspace name="walk_into_workspace" target="{target}"/>
          <PitchToObject name="pitch_to_object" target="{target}"/>
          <ComputeGraspPose name="compute_grasp_pose" target="{target}" pose="{grasp_pose}"/>
        </Sequence>
      </ReactiveSequence>
      <Timeout name="reach_time_limit" msec="5000">
        <ReachGraspPose name="reach_open_loop" pose="{grasp_pose}"/>
      </Timeout>
      <Timeout name="close_time_limit" msec="2000">
        <Gripper name="close_gripper" opening_m="0.0"/>
      </Timeout>
      <PitchBase name="level_base" pitch_deg="0"/>
    </Sequence>
  </BehaviorTree>
</root>
