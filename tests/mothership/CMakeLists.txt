# Mothership tests (issue 5): unit tests of the fusion library and real-process tests of speleo-mothership.

# The dashboard's static server and browser tests.
add_subdirectory(dashboard)
