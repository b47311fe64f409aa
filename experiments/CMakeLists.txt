add_subdirectory(cli)
add_subdirectory(olson2006)
add_subdirectory(figures)
add_subdirectory(treemap_building)
