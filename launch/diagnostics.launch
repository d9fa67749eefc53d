<!-- The diagnostic aggregator for the RATTLE graph: /diagnostics grouped per component on
     /diagnostics_agg (config/diagnostics_aggregator.yaml), e.g. for rqt_robot_monitor or rosdiagnostic. -->
<launch>
  <node pkg="diagnostic_aggregator" type="aggregator_node" name="diagnostic_aggregator" output="log">
    <param name="pub_rate" value="1.0"/>
    <param name="base_path" value=""/>
    <rosparam command="load" file="$(find rattle)/config/diagnostics_aggregator.yaml"/>
  </node>
</launch>
