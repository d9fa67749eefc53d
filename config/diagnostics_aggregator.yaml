# diagnostic_aggregator analyzers for the RATTLE graph (launch/rattle.launch starts the aggregator).
# Every node publishes three statuses on /diagnostics, "<node>: timing", "<node>: inputs" and
# "<node>: state" (rattle_msgs/include/rattle/msgs/node_support.h); they are grouped here per
# component under /diagnostics_agg as "/Rattle/<Component>/<status>". A component missing for
# timeout seconds turns STALE.
analyzers:
  rattle:
    type: diagnostic_aggregator/AnalyzerGroup
    path: Rattle
    analyzers:
      sim:
        type: diagnostic_aggregator/GenericAnalyzer
        path: Simulator
        startswith: ['rattle_sim:']
        expected: ['rattle_sim: timing', 'rattle_sim: inputs', 'rattle_sim: state']
        timeout: 5.0
      estimator:
        type: diagnostic_aggregator/GenericAnalyzer
        path: Estimator
        startswith: ['rattle_estimator:']
        expected: ['rattle_estimator: timing', 'rattle_estimator: inputs', 'rattle_estimator: state']
        timeout: 5.0
      global_planner:
        type: diagnostic_aggregator/GenericAnalyzer
        path: Global planner
        startswith: ['global_planner:']
        expected: ['global_planner: timing', 'global_planner: inputs', 'global_planner: state']
        timeout: 5.0
      local_planner:
        type: diagnostic_aggregator/GenericAnalyzer
        path: Local planner
        startswith: ['local_planner:']
        expected: ['local_planner: timing', 'local_planner: inputs', 'local_planner: state']
        timeout: 5.0
      tube_mpc:
        type: diagnostic_aggregator/GenericAnalyzer
        path: Tube MPC
        startswith: ['tube_mpc:']
        expected: ['tube_mpc: timing', 'tube_mpc: inputs', 'tube_mpc: state']
        timeout: 5.0
