<?xml version='1.0' encoding='UTF-8'?>
<root>
 <tabbed_widget name="Main Window" parent="main_window">
  <Tab tab_name="tde run" containers="1">
   <Container>
    <DockSplitter orientation="|" count="2" sizes="0.500000;0.500000">
     <DockSplitter orientation="-" count="3" sizes="0.333333;0.333333;0.333333">
      <DockArea name="path x-y [m]">
       <plot mode="XYPlot" style="Lines" flip_x="false" flip_y="false">
        <range bottom="0" left="0" right="1" top="1"/>
        <limitY/>
       <curve name="x (true)" curve_x="/sim/ee_pose_true/pose/position/x" curve_y="/sim/ee_pose_true/pose/position/y" color="#1f77b4"/>
       <curve name="x_d" curve_x="/tde/reference/pose/position/x" curve_y="/tde/reference/pose/position/y" color="#d62728"/>
       </plot>
      </DockArea>
      <DockArea name="|e| [m]">
       <plot mode="TimeSeries" style="Lines" flip_x="false" flip_y="false">
        <range bottom="0" left="0" right="1" top="1"/>
        <limitY/>
       <curve name="/tde/tracking_error/e_norm/position" color="#1f77b4"/>
       </plot>
      </DockArea>
      <DockArea name="e = x_d - x [m]">
       <plot mode="TimeSeries" style="Lines" flip_x="false" flip_y="false">
        <range bottom="0" left="0" right="1" top="1"/>
        <limitY/>
       <curve name="/tde/tracking_error/e_x/position" color="#1f77b4"/>
       <curve name="/tde/tracking_error/e_y/position" color="#d62728"/>
       <curve name="/tde/tracking_error/e_z/position" color="#2ca02c"/>
       </plot>
      </DockArea>
     </DockSplitter>
     <DockSplitter orientation="-" count="3" sizes="0.333333;0.333333;0.333333">
      <DockArea name="torque [N m]">
       <plot mode="TimeSeries" style="Lines" flip_x="false" flip_y="false">
        <range bottom="0" left="0" right="1" top="1"/>
        <limitY/>
       <curve name="/tde/command_stamped/joint1/effort" color="#1f77b4"/>
       <curve name="/tde/command_stamped/joint2/effort" color="#d62728"/>
       </plot>
      </DockArea>
      <DockArea name="sliding variable s">
       <plot mode="TimeSeries" style="Lines" flip_x="false" flip_y="false">
        <range bottom="0" left="0" right="1" top="1"/>
        <limitY/>
       <curve name="/tde/diagnostics/s_0/position" color="#1f77b4"/>
       <curve name="/tde/diagnostics/s_1/position" color="#d62728"/>
       </plot>
      </DockArea>
      <DockArea name="afntsm: k, rho, sigma">
       <plot mode="TimeSeries" style="Lines" flip_x="false" flip_y="false">
        <range bottom="0" left="0" right="1" top="1"/>
        <limitY/>
       <curve name="/tde/diagnostics/fuzzy_k_0/position" color="#1f77b4"/>
       <curve name="/tde/diagnostics/fuzzy_k_1/position" color="#d62728"/>
       <curve name="/tde/diagnostics/rho_0/position" color="#2ca02c"/>
       <curve name="/tde/diagnostics/rho_1/position" color="#ff7f0e"/>
       <curve name="/tde/diagnostics/sigma_0/position" color="#9467bd"/>
       <curve name="/tde/diagnostics/sigma_1/position" color="#8c564b"/>
       </plot>
      </DockArea>
     </DockSplitter>
     </DockSplitter>
   </Container>
  </Tab>
  <currentTabIndex index="0"/>
 </tabbed_widget>
 <use_relative_time_offset enabled="1"/>
 <Plugins>
  <plugin ID="DataLoad MCAP"/>
 </Plugins>
 <customMathEquations/>
 <snippets/>
</root>
