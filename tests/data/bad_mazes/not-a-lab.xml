<Maze Width="6" Height="4"/>
