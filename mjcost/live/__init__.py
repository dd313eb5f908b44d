"""Planning while the person is seen frame by frame: prediction, receding-horizon CHOMP, streaming execution."""
