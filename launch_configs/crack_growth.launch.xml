<!-- A run that goes from healthy to a severe 2.5 mm crack by itself: the crack grows linearly
     over 10 minutes, starting 30 s in; watch the gear mesh status go OK -> WARN -> ERROR. -->
<launch>
  <arg name="gearbox_sim" default="gearbox_sim" description="path of the gearbox_sim executable"/>
  <node exec="$(var gearbox_sim)" name="gearbox_sim" namespace="gearbox" output="screen">
    <param from="$(dirname)/crack_growth.params.yaml"/>
  </node>
</launch>
