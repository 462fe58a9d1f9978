# The edges, in four rooms with one-way dependencies: cli -> http, sweep; http -> json; sweep -> json.
# Each room's include directory is PUBLIC on its own target only, so a room that includes a header
# of a room it does not link fails to compile. One binary: ecaso (cli/main.cpp).
add_subdirectory(json)
add_subdirectory(sweep)
add_subdirectory(http)
add_subdirectory(cli)
