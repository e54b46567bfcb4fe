<!-- Load torque steps on a cracked gearbox: 60 N m, 90 N m from 10 s, 30 N m from 20 s,
     60 N m again from 30 s (a torque change must not be mistaken for a crack). -->
<launch>
  <arg name="gearbox_sim" default="gearbox_sim" description="path of the gearbox_sim executable"/>
  <node exec="$(var gearbox_sim)" name="gearbox_sim" namespace="gearbox" output="screen">
    <param from="$(dirname)/torque_steps.params.yaml"/>
  </node>
</launch>
