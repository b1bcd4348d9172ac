//! A* and Dijkstra on the fine obstacle raster.
