"""Experiments: commands that run the launched set for a long while and write a report with its
seed (`rosco experiment NAME -o docs/results/NAME/`). They judge by the simulator's ground truth,
read here only; the product never does."""
