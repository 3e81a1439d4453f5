"""Abnormal-gait recognition (seed 001 §III).

Angle-histogram features, SVM, BiLSTM and the evaluation protocols.
"""
