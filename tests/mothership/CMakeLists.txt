# Mothership tests (issue 5): unit tests of the fusion library and real-process tests of speleo-mothership.
