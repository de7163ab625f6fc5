<Lab Name="tiny" Width="6" Height="4">
  <Target X="7" Y="3" Radius="1.0"/>
  <Row Pos="2" Pattern="     |      "/>
  <Row Pos="1" Pattern="            "/>
  <Row Pos="0" Pattern="  |         "/>
</Lab>
