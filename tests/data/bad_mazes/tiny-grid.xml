<Grid>
  <Position X="1" Y="1" Dir="90"/>
</Grid>
