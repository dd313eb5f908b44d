"""Mocap in, demonstrations out: recordings and their readers (NTU, C3D, BVH), levelling, actor selection, and the synthetic generator."""
