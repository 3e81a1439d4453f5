"""Abnormal-gait recognition: angle-histogram features, SVM, BiLSTM and evaluation protocols (seed 001 §III)."""
