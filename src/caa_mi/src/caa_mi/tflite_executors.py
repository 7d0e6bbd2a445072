"""The two executors of MediaPipe's TFLite face models, behind one call.

``opencv`` is OpenCV's DNN module reading the .tflite file; ``torch`` is this project's
torch graph (:mod:`caa_mi.tflite_torch`). Both take an (N, H, W, C) float32 array and
return the model's outputs, in the file's order and TFLite's (NHWC) shapes, as numpy
arrays. On the CPU OpenCV is the faster of the two on these files, two to three times in
one thread (``rosrun caa_mi bench_head_pose`` prints both): the networks are 37-45 small
batch-1 convolutions, where torch's per-operator overhead (a pad, an add and an activation
each its own pass) outweighs the arithmetic, and OpenCV fuses them in hand-written
kernels. So ``auto``, the default, is OpenCV on the CPU and torch on a CUDA device, the
only one of the two that runs there.
"""
import cv2
import numpy as np

import tflite

#: The executor names a node or command takes; ``auto`` picks by device.
EXECUTORS = ("auto", "opencv", "torch")


class TfliteError(ValueError):
    """The model file cannot be read, or an executor cannot run what it holds."""


def resolve_executor(executor, device):
    """The executor that runs on ``device`` ("cpu" or "cuda[:N]") for the name asked for;
    ValueError for an unknown name or OpenCV on a CUDA device."""
    if executor not in EXECUTORS:
        raise ValueError("executor %r: use one of %s" % (executor, ", ".join(EXECUTORS)))
    on_cpu = str(device) == "cpu"
    if executor == "auto":
        return "opencv" if on_cpu else "torch"
    if executor == "opencv" and not on_cpu:
        raise ValueError("executor opencv runs on the CPU only: use executor torch (or auto) "
                         "for device %s" % device)
    return executor


def load_model(path, executor="auto", device="cpu"):
    """The model at ``path`` on the executor :func:`resolve_executor` picks; torch is
    imported only when it runs."""
    if resolve_executor(executor, device) == "opencv":
        return OpencvTfliteModel(path)
    from caa_mi.tflite_torch import TfliteModel
    return TfliteModel(path, device)


def _output_layout(path):
    """(names, shapes) of the file's outputs in its own order, from the flatbuffer."""
    try:
        with open(path, "rb") as stream:
            graph = tflite.Model.GetRootAsModel(stream.read(), 0).Subgraphs(0)
        tensors = [graph.Tensors(graph.Outputs(i)) for i in range(graph.OutputsLength())]
        return ([t.Name().decode() for t in tensors],
                [tuple(t.ShapeAsNumpy().tolist()) for t in tensors])
    except Exception as error:  # OSError, or a malformed flatbuffer
        raise TfliteError("cannot read the TFLite model %s: %s" % (path, error)) from None


class OpencvTfliteModel:
    """A .tflite file in OpenCV's DNN module; call with NHWC float input, get NHWC outputs.

    OpenCV's importer fixes the batch of the graph's reshapes at the file's (1), so a batch
    runs one image at a time."""

    def __init__(self, path):
        self.path = path
        self.output_names, self._shapes = _output_layout(path)
        try:
            self._net = cv2.dnn.readNetFromTFLite(path)
        except cv2.error as error:
            raise TfliteError("OpenCV cannot run the TFLite model %s: %s"
                                  % (path, str(error).strip())) from None

    def _one(self, image):
        self._net.setInput(np.ascontiguousarray(image[None].transpose(0, 3, 1, 2)))
        blobs = self._net.forward(self.output_names)
        outputs = []
        for blob, shape in zip(blobs, self._shapes):
            if blob.ndim == 4 and len(shape) == 4:
                blob = blob.transpose(0, 2, 3, 1)  # OpenCV's NCHW back to TFLite's NHWC
            outputs.append(blob.reshape(shape))
        return outputs

    def __call__(self, image):
        """Run on ``image``: an (N, H, W, C) float array; return NHWC numpy outputs."""
        images = np.asarray(image, dtype=np.float32)
        each = [self._one(images[k]) for k in range(images.shape[0])]
        return [np.concatenate(parts) for parts in zip(*each)]
