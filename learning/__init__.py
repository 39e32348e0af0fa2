"""The learner: datasets, classifiers and the practice/classify/retrain actions."""
