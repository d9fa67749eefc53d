<!-- The whole RATTLE stack in simulation: plant, estimator, global planner, local planner, tube MPC.
     roslaunch rattle rattle.launch scenario:=/path/to/scenario.yaml [real_time_factor:=5] [rviz:=true]
     Every node reads the same scenario; each component's settings are in config/<component>.yaml. -->
<launch>
  <arg name="scenario" default="$(find rattle)/config/scenarios/iss_astronaut_replan.yaml"/>
  <arg name="real_time_factor" default="1.0" doc="simulated seconds per wall second; 0 = as fast as possible"/>
  <arg name="slowdown" default="1.0" doc="emulate a slower flight computer: every node's compute takes this many times longer"/>
  <arg name="rviz" default="false"/>

  <param name="/use_sim_time" value="true"/>

  <include file="$(find rattle)/launch/sim.launch">
    <arg name="scenario" value="$(arg scenario)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
  </include>

  <include file="$(find rattle)/launch/estimator.launch">
    <arg name="scenario" value="$(arg scenario)"/>
    <arg name="slowdown" value="$(arg slowdown)"/>
  </include>

  <include file="$(find rattle)/launch/global_planner.launch">
    <arg name="scenario" value="$(arg scenario)"/>
  </include>

  <include file="$(find rattle)/launch/local_planner.launch">
    <arg name="scenario" value="$(arg scenario)"/>
  </include>

  <include file="$(find rattle)/launch/tube_mpc.launch">
    <arg name="scenario" value="$(arg scenario)"/>
    <arg name="slowdown" value="$(arg slowdown)"/>
  </include>

  <!-- /diagnostics of every node, grouped per component on /diagnostics_agg -->
  <include file="$(find rattle)/launch/diagnostics.launch"/>

  <!-- the estimate, its 1 sigma and the truth, Gamma and the weights off, the tube's Z: text markers for rviz -->
  <node if="$(arg rviz)" pkg="rattle" type="estimate_display.py" name="estimate_display">
    <param name="scenario" value="$(arg scenario)"/>
  </node>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find rattle)/config/rattle.rviz"/>
</launch>
