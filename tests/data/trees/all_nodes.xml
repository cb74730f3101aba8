<?xml version="1.0" encoding="UTF-8"?>
<!-- One of every built-in node the loader accepts, plus registry leaves. -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence name="seq">
      <Fallback name="fb">
        <AlwaysFailure name="never"/>
        <AlwaysSuccess name="always"/>
      </Fallback>
      <ReactiveSequence name="rseq">
        <Flag name="guard" flag="{ok}"/>
        <ReactiveFallback name="rfb">
          <Inverter name="inv">
            <Scripted name="inv_child" script="S"/>
          </Inverter>
          <ForceSuccess name="fs">
            <Scripted name="fs_child" script="F"/>
          </ForceSuccess>
        </ReactiveFallback>
      </ReactiveSequence>
      <Parallel name="par" success_count="2" failure_count="1">
        <ForceFailure name="ff">
          <Scripted name="ff_child" script="R"/>
        </ForceFailure>
        <RetryUntilSuccessful name="retry" num_attempts="3">
          <Action ID="Scripted" name="retry_child" script="F,S"/>
        </RetryUntilSuccessful>
        <Timeout name="timeout" msec="500">
          <Delay name="delay" delay_msec="40">
            <Sleep name="sleep" msec="60"/>
          </Delay>
        </Timeout>
      </Parallel>
      <SubTree ID="Child" name="child" level="{ok}"/>
    </Sequence>
  </BehaviorTree>

  <BehaviorTree ID="Child">
    <Condition ID="Flag" name="child_flag" flag="{level}"/>
  </BehaviorTree>
</root>
