"""tde_viz: the run made visible. `tde-live` serves the graph's topics to Foxglove over a
WebSocket on the loopback interface; `layouts/` holds a Foxglove and a PlotJuggler layout for the
graph's bags. The markers they show are drawn by tde_msgs_bridge.markers (in the recorder)."""
