# mothership/: speleo-mothership (issue 5). Filled in by the mothership work.
