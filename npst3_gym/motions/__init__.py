"""Motions from files and the bundled styles: readers (CSV, Vicon log, C3D, BVH), content files, style
demonstrations and their generator. Imports only :mod:`npst3_gym.core`."""
