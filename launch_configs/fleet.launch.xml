<!-- A fleet of three gearboxes, each in its own namespace, with different cracks:
     /fleet/gearbox_1 healthy, /fleet/gearbox_2 0.8 mm, /fleet/gearbox_3 1.6 mm. -->
<launch>
  <arg name="gearbox_sim" default="gearbox_sim" description="path of the gearbox_sim executable"/>
  <node exec="$(var gearbox_sim)" name="gearbox_sim" namespace="fleet/gearbox_1" output="screen">
    <param from="$(dirname)/fleet.params.yaml"/>
  </node>
  <node exec="$(var gearbox_sim)" name="gearbox_sim" namespace="fleet/gearbox_2" output="screen">
    <param from="$(dirname)/fleet.params.yaml"/>
  </node>
  <node exec="$(var gearbox_sim)" name="gearbox_sim" namespace="fleet/gearbox_3" output="screen">
    <param from="$(dirname)/fleet.params.yaml"/>
  </node>
</launch>
