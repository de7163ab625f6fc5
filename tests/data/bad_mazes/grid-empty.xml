<Grid>
</Grid>
