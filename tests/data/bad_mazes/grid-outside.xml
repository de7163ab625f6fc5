<Grid>
  <Position X="1" Y="9" Dir="90"/>
</Grid>
