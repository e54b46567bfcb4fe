<!-- The seed's gearbox with a 1.2 mm root crack on tooth 0 of the driven gear. -->
<launch>
  <arg name="gearbox_sim" default="gearbox_sim" description="path of the gearbox_sim executable"/>
  <node exec="$(var gearbox_sim)" name="gearbox_sim" namespace="gearbox" output="screen">
    <param from="$(dirname)/cracked.params.yaml"/>
  </node>
</launch>
