"""Archistat: structural-architectural design methods as a library and a Voila app."""
import os

# OpenCV reads this cap once, when cv2 is first imported (FACTS.md): set it before any module
# can import cv2, so a decompression bomb cannot decode to gigabytes. 4096² covers every image
# the Irregular tool accepts; uploads are also checked from their headers before decoding.
os.environ.setdefault("OPENCV_IO_MAX_IMAGE_PIXELS", str(4096 * 4096))

# The solvers' matrices are small (a 14-room proxy problem, a 12-block arch): OpenBLAS worker
# threads only fight the other kernels of a 2-core server, and one small SVD went from 0.3 ms
# to 50 ms that way. It must be set before numpy is first imported to take effect.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
