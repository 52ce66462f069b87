# relay/: speleo-relay and the Earth station (issue 6). Filled in by the relay work.
