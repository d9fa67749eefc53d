<!-- The information-aware local planner alone (topics in rattle_local_planner/README.md). -->
<launch>
  <arg name="scenario" default="$(find rattle)/config/scenarios/iss_two_walls.yaml"/>
  <arg name="config" default="$(find rattle)/config/local_planner.yaml"/>
  <arg name="estimator_settings" default="$(find rattle)/config/estimator.yaml" doc="the estimator's settings: the plans' measurement model"/>
  <arg name="replan_period" default="12.0"/>  <!-- T_l, s of ROS time -->
  <arg name="max_state_age" default="1.0"/>   <!-- s; older odometry is stale -->
  <arg name="slowdown" default="1.0"/>        <!-- >= 1: emulate a slower flight computer -->
  <node pkg="rattle" type="rattle_local_planner_node" name="local_planner" output="screen" required="true">
    <param name="config" value="$(arg config)"/>
    <param name="scenario" value="$(arg scenario)"/>
    <param name="estimator_settings" value="$(arg estimator_settings)"/>
    <param name="replan_period" value="$(arg replan_period)"/>
    <param name="max_state_age" value="$(arg max_state_age)"/>
    <param name="timing/slowdown" value="$(arg slowdown)"/>
  </node>
</launch>
