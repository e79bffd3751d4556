"""A PyTorch training-like neighbour process for bench/contention.sh: what shares an ECU's cores
with the engine when a user fine-tunes or logs beside it.

    /usr/bin/python3 bench/training_neighbour.py [--threads 1]

Trains a small CNN (3 conv layers and a linear head, about 0.3 M parameters) with SGD on random
64x64 RGB batches of 16, forever, until killed: CPU-bound, on `--threads` intra-op threads, and
memory-hungry the way training is (activations, gradients and weights through the caches every
step), which a shell busy loop is not. contention.sh starts it with `nice -n 19`; nothing is
written anywhere.
"""

import argparse

import torch


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads (default 1)")
    args = parser.parse_args()
    if args.threads < 1:
        parser.error(f"--threads: expected a count >= 1, found {args.threads}")
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    model = torch.nn.Sequential(
        torch.nn.Conv2d(3, 32, 3, stride=2, padding=1), torch.nn.ReLU(),    # [16, 32, 32, 32]
        torch.nn.Conv2d(32, 64, 3, stride=2, padding=1), torch.nn.ReLU(),   # [16, 64, 16, 16]
        torch.nn.Conv2d(64, 128, 3, stride=2, padding=1), torch.nn.ReLU(),  # [16, 128, 8, 8]
        torch.nn.Flatten(), torch.nn.Linear(128 * 8 * 8, 10))               # [16, 10]
    optimiser = torch.optim.SGD(model.parameters(), lr=1e-3, momentum=0.9)
    images = torch.randn(16, 3, 64, 64)
    labels = torch.randint(0, 10, (16,))
    while True:
        optimiser.zero_grad()
        loss = torch.nn.functional.cross_entropy(model(images), labels)
        loss.backward()
        optimiser.step()


if __name__ == "__main__":
    main()
