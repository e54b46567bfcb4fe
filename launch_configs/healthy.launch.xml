<!-- The seed's gearbox, healthy, 60 N m, real time, in namespace /gearbox.
     ros2 launch launch_configs/healthy.launch.xml gearbox_sim:=/abs/path/to/gearbox_sim -->
<launch>
  <arg name="gearbox_sim" default="gearbox_sim" description="path of the gearbox_sim executable"/>
  <node exec="$(var gearbox_sim)" name="gearbox_sim" namespace="gearbox" output="screen">
    <param from="$(dirname)/healthy.params.yaml"/>
  </node>
</launch>
