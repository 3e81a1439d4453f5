"""The BiLSTM network of seed 001 §III.C.2 (imports PyTorch: load it only when needed)."""

from __future__ import annotations

import torch
from torch import nn

__all__ = ["BiLSTMNet"]


class BiLSTMNet(nn.Module):
    """One bidirectional LSTM layer → last output of each direction → fully connected.

    Parameters
    ----------
    n_inputs
        Input features per frame ``K`` (seed 001: 30).
    hidden_size
        LSTM units per direction ``N_h`` (seed 001: 512).
    n_classes
        Outputs (logits; the softmax is in the loss or in ``predict_proba``).
    """

    def __init__(self, n_inputs: int, hidden_size: int, n_classes: int) -> None:
        super().__init__()
        self.lstm = nn.LSTM(n_inputs, hidden_size, batch_first=True, bidirectional=True)
        self.fc = nn.Linear(2 * hidden_size, n_classes)

    def forward(self, x: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """Logits ``(batch, n_classes)`` of zero-padded ``x (batch, frames, K)``.

        "The last element" is, per direction, the output after the sequence's last
        true frame: the forward state at frame ``lengths − 1`` and the backward state
        at frame 0 (``h_n`` of the packed sequence), concatenated.
        """
        packed = nn.utils.rnn.pack_padded_sequence(x, lengths.cpu(), batch_first=True,
                                                   enforce_sorted=False)
        _, (h, _) = self.lstm(packed)
        return self.fc(torch.cat([h[0], h[1]], dim=1))
