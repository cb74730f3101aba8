<?xml version="1.0" encoding="UTF-8"?>
<!--
  Search - Approach - Grasp (paper Sec. III), BehaviorTree.CPP v4 format, loaded onto py_trees by
  sag_app.tree.loader. Ticked every 20 ms of simulation time.

  DRAFT: the leaf IDs and ports below are the contract for the mission leaves (registered in
  sag_app.mission.registry.build_registry); change both together.

  Reactivity: Approach and Grasp (before the open-loop reach) are ReactiveSequences guarded by
  ObjectDetected with a short re-acquire grace; losing the object fails the phase, and the
  outer RetryUntilSuccessful starts over from Search.

  Recovery: after closing, GraspHeld checks what the hand senses (finger positions, finger
  actuator force, the camera: sag_app/mission/held.py). Nothing held: hold the arm still (no feed-forward), open, back the wrist off,
  re-acquire the object (the wrist back to its posture at the last centred sighting, then the
  look-at servo), and retry from the servoed part of the Grasp, at
  most 3 attempts (a preparation that has not converged in 20 s also fails its attempt); then the Grasp fails and the mission starts over from Search. While carrying,
  GraspHeld guards the posture: a slip or drop opens the gripper, backs the wrist off and fails
  Carry, and the mission starts over (Search
  succeeds at once if the object is in view: re-acquire, approach, grasp again). The root
  succeeds only after Carry, with the object sensed in the hand for 2 s in the carry posture
  (the hold the success metric asks for); after 5 failed mission
  attempts it fails (metrics.json "failure" says why: sag_app/mission/failure.py).

  Safe stop: every tick first asks GaitRunning (the locomotion controller's torque monitor,
  sag_app/mission/safe_stop.py). Once a leg motor has fallen short the legs stand, lowered,
  whatever the tree asks; the mission is halted, the arm folds and the root fails (never
  SUCCESS after it; "failure" motor_fault).
-->
<root BTCPP_format="4" main_tree_to_execute="SAG">
  <BehaviorTree ID="SAG">
    <ReactiveSequence name="sag">
      <Fallback name="gait_or_safe_stop">
        <GaitRunning name="gait_running"/>
        <SubTree ID="SafeStop" name="SafeStop"/>
      </Fallback>
      <RetryUntilSuccessful name="mission_attempts" num_attempts="5">
        <Sequence name="search_approach_grasp_carry">
          <SubTree ID="Search" name="Search" target="{object}"/>
          <SubTree ID="Approach" name="Approach" target="{object}"/>
          <SubTree ID="Grasp" name="Grasp" target="{object}"/>
          <SubTree ID="Carry" name="Carry" target="{object}"/>
        </Sequence>
      </RetryUntilSuccessful>
    </ReactiveSequence>
  </BehaviorTree>

  <!-- The legs stopped for a motor (GaitRunning fails, latched): the mission is halted (the
       ReactiveSequence), the arm folds to the Search's home reference (the gripper keeps its
       reference: what it holds stays held; the legs hold their lowered stand) and the root
       fails. Bounded: a fold that does not settle in 6 s ends the tree all the same. -->
  <BehaviorTree ID="SafeStop">
    <ForceFailure name="safe_stop">
      <Timeout name="fold_time_limit" msec="6000">
        <ArmPosture name="fold_arm" posture="fold"/>
      </Timeout>
    </ForceFailure>
  </BehaviorTree>

  <!-- III-A: arm home; wrist along its circle to A, end-effector backward scan; the same at B;
       nothing found: home, turn the base 180 deg, start again. Detection pre-empts it all.
       After every full circle (two passes) seen from one place, walk 1.5 m to a new vantage
       point the obstacle map leaves clear (something may hide the object from here); the
       Search fails after 8 passes (4 vantage points), and the mission starts over. -->
  <BehaviorTree ID="Search">
    <ReactiveFallback name="search">
      <ObjectDetected name="object_found" target="{target}" grace_msec="0"/>
      <RetryUntilSuccessful name="scan_passes" num_attempts="8">
        <ForceFailure name="scan_again">
          <Sequence name="scan">
            <ArmPosture name="arm_home" posture="home"/>
            <FrontScan name="scan_ahead"/>
            <WristArc name="wrist_to_A" to="A"/>
            <EndEffectorScan name="scan_at_A" at="A"/>
            <WristArc name="wrist_to_B" to="B"/>
            <EndEffectorScan name="scan_at_B" at="B"/>
            <ArmPosture name="arm_home_again" posture="home"/>
            <TurnBase name="turn_around" angle_deg="180"/>
            <MoveToVantage name="new_vantage" step_m="1.5" timeout_s="12"/>
          </Sequence>
        </ForceFailure>
      </RetryUntilSuccessful>
    </ReactiveFallback>
  </BehaviorTree>

  <!-- III-B: wrist to the intersection of its circle with base->object (A or B on the forbidden
       arc); align the base heading while IBVS keeps the object in view; walk until 0.7 m.
       Before the walk (our addition, sag_app/mission/way.py): where the floor the body covers
       first is unknown, after a turn to a new heading or near a mapped obstacle, the camera
       looks at it, then finds the object again; a look that does not find it fails the
       Approach. -->
  <BehaviorTree ID="Approach">
    <Sequence name="approach">
      <ReactiveSequence name="approach_turn">
        <ObjectDetected name="object_in_view" target="{target}" grace_msec="500"/>
        <Sequence name="approach_steps">
          <WristToSearchCircle name="wrist_toward_object" target="{target}"/>
          <AlignHeading name="align_heading" target="{target}" tolerance_deg="5"/>
        </Sequence>
      </ReactiveSequence>
      <Fallback name="the_way_known">
        <WaySeen name="way_seen"/>
        <Sequence name="look_at_the_way">
          <ForceSuccess name="looked_at_the_way">
            <Timeout name="look_time_limit" msec="6000">
              <LookAtTheWay name="look_at_floor_ahead"/>
            </Timeout>
          </ForceSuccess>
          <Timeout name="look_back_time_limit" msec="6000">
            <LookForObject name="look_back_at_object" target="{target}" return_to_sighting="true"/>
          </Timeout>
        </Sequence>
      </Fallback>
      <ReactiveSequence name="approach_walk">
        <ObjectDetected name="object_in_view_walking" target="{target}" grace_msec="500"/>
        <WalkToObject name="walk_to_object" target="{target}" distance_m="0.7"/>
      </ReactiveSequence>
    </Sequence>
  </BehaviorTree>

  <!-- III-C: wrist at the object's height and closer in; walk the object into the workspace;
       pitch the base (eq. 14); then, vision off, reach open loop, close, level the base; check
       the hand. A miss: open, back off, re-acquire, and the next attempt. -->
  <BehaviorTree ID="Grasp">
    <RetryUntilSuccessful name="grasp_attempts" num_attempts="3">
      <Sequence name="grasp_attempt">
        <ReactiveSequence name="grasp_servo">
          <ObjectDetected name="object_still_in_view" target="{target}" grace_msec="500"/>
          <Timeout name="prepare_time_limit" msec="20000">
            <Sequence name="grasp_prepare">
              <Gripper name="open_gripper" opening_m="0.085"/>
              <WristToObjectHeight name="wrist_to_object_height" target="{target}"/>
              <WalkIntoWorkspace name="walk_into_workspace" target="{target}"/>
              <PitchToObject name="pitch_to_object" target="{target}"/>
              <ComputeGraspPose name="compute_grasp_pose" target="{target}" pose="{grasp_pose}"/>
            </Sequence>
          </Timeout>
        </ReactiveSequence>
        <Fallback name="grasp_or_recover">
          <Sequence name="reach_and_close">
            <Timeout name="reach_time_limit" msec="5000">
              <ReachGraspPose name="reach_open_loop" pose="{grasp_pose}"/>
            </Timeout>
            <Timeout name="close_time_limit" msec="2000">
              <Gripper name="close_gripper" opening_m="0.0"/>
            </Timeout>
            <PitchBase name="level_base" pitch_deg="0" keep_nose_up="true"/>
            <GraspHeld name="grasp_held" on_loss="missed"/>
          </Sequence>
          <ForceFailure name="next_attempt">
            <Sequence name="recover">
              <ArmPosture name="hold_still" posture="hold"/>
              <Gripper name="release" opening_m="0.085"/>
              <ForceSuccess name="backed_off">
                <Timeout name="back_off_time_limit" msec="4000">
                  <BackOff name="back_off" target="{target}"/>
                </Timeout>
              </ForceSuccess>
              <Timeout name="reacquire_time_limit" msec="8000">
                <LookForObject name="reacquire" target="{target}" return_to_sighting="true"/>
              </Timeout>
            </Sequence>
          </ForceFailure>
        </Fallback>
      </Sequence>
    </RetryUntilSuccessful>
  </BehaviorTree>

  <!-- Lift and hold while the hand senses the object. A loss (drop, slip, or a hold the hand no
       longer senses) fails it: hold the arm still without feed-forward, open the gripper and
       back the wrist off first, so that nothing
       still between the pads is carried off by the next Approach's arm motion; then the
       mission retries. -->
  <BehaviorTree ID="Carry">
    <Fallback name="carry_or_let_go">
      <ReactiveSequence name="carry">
        <GraspHeld name="still_held" on_loss="dropped"/>
        <Sequence name="carry_and_hold">
          <ArmPosture name="carry_posture" posture="carry"/>
          <Sleep name="hold_in_carry" msec="2000"/>
        </Sequence>
      </ReactiveSequence>
      <ForceFailure name="carry_lost">
        <Sequence name="let_go">
          <ArmPosture name="hold_after_loss" posture="hold"/>
          <Gripper name="open_after_loss" opening_m="0.085"/>
          <ForceSuccess name="backed_off_after_loss">
            <Timeout name="back_off_after_loss_time_limit" msec="4000">
              <BackOff name="back_off_after_loss" target="{target}"/>
            </Timeout>
          </ForceSuccess>
        </Sequence>
      </ForceFailure>
    </Fallback>
  </BehaviorTree>
</root>
