<Grid>
  <Position X="1" Y="1" Dir="45"/>
</Grid>
