"""Run a TensorFlow Lite model in torch: the operators MediaPipe's face models use.

The flatbuffer is parsed with the ``tflite`` package; weights (float32, or float16 behind
DEQUANTIZE) become torch tensors once, and the graph becomes a list of torch calls.
Activations are kept in torch's NCHW layout; TFLite's NHWC shapes are honoured where they
matter (PAD, RESHAPE, CONCATENATION). Supported: CONV_2D, DEPTHWISE_CONV_2D, ADD, RELU,
PRELU, PAD, MAX_POOL_2D, RESHAPE, CONCATENATION, DEQUANTIZE. OpenCV's DNN module, which
reads the same files, is the tests' oracle.
"""
import numpy as np
import torch
import torch.nn.functional as F

import tflite
from caa_mi.tflite_executors import TfliteError
from tflite.BuiltinOperator import BuiltinOperator
from tflite.TensorType import TensorType

_OP_NAMES = {v: k for k, v in vars(BuiltinOperator).items() if not k.startswith("_")}
_SAME = 0  # tflite.Padding.SAME
_ACTIVATIONS = {0: None, 1: F.relu, 3: lambda x: torch.clamp(x, 0.0, 6.0)}
_NUMPY_TYPES = {TensorType.FLOAT32: np.float32, TensorType.FLOAT16: np.float16,
                TensorType.INT32: np.int32}


def _options(op, cls):
    table = op.BuiltinOptions()
    options = cls()
    options.Init(table.Bytes, table.Pos)
    return options


def _same_padding(size, kernel, stride, dilation=1):
    """TFLite's SAME padding: (before, after), the extra cell after."""
    effective = (kernel - 1) * dilation + 1
    out = -(-size // stride)
    total = max((out - 1) * stride + effective - size, 0)
    return total // 2, total - total // 2


class TfliteModel:
    """A TFLite graph as torch operations; call with NHWC float input, get NHWC outputs."""

    def __init__(self, path, device="cpu"):
        try:
            with open(path, "rb") as stream:
                data = stream.read()
            model = tflite.Model.GetRootAsModel(data, 0)
            graph = model.Subgraphs(0)
        except Exception as error:  # OSError, or a malformed flatbuffer
            raise TfliteError("cannot read the TFLite model %s: %s" % (path, error)) from None
        self.path = path
        self.device = torch.device(device)
        self._model, self._graph = model, graph
        self.shapes = {i: tuple(graph.Tensors(i).ShapeAsNumpy().tolist())
                       if graph.Tensors(i).ShapeLength() else ()
                       for i in range(graph.TensorsLength())}
        self.inputs = [graph.Inputs(i) for i in range(graph.InputsLength())]
        self.outputs = [graph.Outputs(i) for i in range(graph.OutputsLength())]
        self.output_names = [graph.Tensors(i).Name().decode() for i in self.outputs]
        self._constants = {}
        for i in range(graph.TensorsLength()):
            tensor = graph.Tensors(i)
            buffer = model.Buffers(tensor.Buffer()).DataAsNumpy()
            if isinstance(buffer, np.ndarray) and buffer.size:
                dtype = _NUMPY_TYPES.get(tensor.Type())
                if dtype is None:
                    raise TfliteError("%s: tensor %d has an unsupported type %d"
                                      % (path, i, tensor.Type()))
                self._constants[i] = np.frombuffer(buffer.tobytes(), dtype=dtype).reshape(
                    self.shapes[i])
        self._steps = [self._compile(graph.Operators(k)) for k in range(graph.OperatorsLength())]

    def _const(self, index):
        return self._constants[index]

    def _weight(self, array):
        return torch.from_numpy(np.ascontiguousarray(array, dtype=np.float32)).to(self.device)

    def _compile(self, op):
        code = self._model.OperatorCodes(op.OpcodeIndex())
        kind = _OP_NAMES.get(max(code.BuiltinCode(), code.DeprecatedBuiltinCode()), "?")
        ins = [op.Inputs(i) for i in range(op.InputsLength())]
        out = op.Outputs(0)
        builder = getattr(self, "_op_" + kind.lower(), None)
        if builder is None:
            raise TfliteError("%s: operator %s is not supported" % (self.path, kind))
        return builder(op, ins, out)

    # Each builder returns a function values -> None that stores its output.

    def _op_dequantize(self, op, ins, out):
        self._constants[out] = self._const(ins[0]).astype(np.float32)
        return None

    def _conv_like(self, ins, out, options, depthwise):
        weights = self._const(ins[1])  # [out, h, w, in] or [1, h, w, out]
        bias = self._weight(self._const(ins[2])) if len(ins) > 2 and ins[2] >= 0 else None
        if depthwise:
            weight = self._weight(np.transpose(weights, (3, 0, 1, 2)))  # [out, 1, h, w]
        else:
            weight = self._weight(np.transpose(weights, (0, 3, 1, 2)))
        kh, kw = weights.shape[1], weights.shape[2]
        stride = (options.StrideH(), options.StrideW())
        dilation = (options.DilationHFactor() or 1, options.DilationWFactor() or 1)
        _, in_h, in_w, in_c = self.shapes[ins[0]]
        pad = (0, 0, 0, 0)
        if options.Padding() == _SAME:
            top, bottom = _same_padding(in_h, kh, stride[0], dilation[0])
            left, right = _same_padding(in_w, kw, stride[1], dilation[1])
            pad = (left, right, top, bottom)
        groups = in_c if depthwise else 1
        activation = _ACTIVATIONS[options.FusedActivationFunction()]
        source = ins[0]

        def conv(values):
            x = values[source]
            if any(pad):
                x = F.pad(x, pad)
            y = F.conv2d(x, weight, bias, stride, 0, dilation, groups)
            values[out] = activation(y) if activation else y
        return conv

    def _op_conv_2d(self, op, ins, out):
        return self._conv_like(ins, out, _options(op, tflite.Conv2DOptions), depthwise=False)

    def _op_depthwise_conv_2d(self, op, ins, out):
        return self._conv_like(ins, out, _options(op, tflite.DepthwiseConv2DOptions),
                               depthwise=True)

    def _op_add(self, op, ins, out):
        activation = _ACTIVATIONS[_options(op, tflite.AddOptions).FusedActivationFunction()]
        a, b = ins

        def add(values):
            y = values[a] + values[b]
            values[out] = activation(y) if activation else y
        return add

    def _op_relu(self, op, ins, out):
        source = ins[0]

        def relu(values):
            values[out] = F.relu(values[source])
        return relu

    def _op_prelu(self, op, ins, out):
        alpha = self._weight(self._const(ins[1]).reshape(-1))
        source = ins[0]

        def prelu(values):
            values[out] = F.prelu(values[source], alpha)
        return prelu

    def _op_pad(self, op, ins, out):
        pads = self._const(ins[1]).reshape(4, 2)  # NHWC: [[n], [h], [w], [c]] (before, after)
        torch_pad = (int(pads[2, 0]), int(pads[2, 1]), int(pads[1, 0]), int(pads[1, 1]),
                     int(pads[3, 0]), int(pads[3, 1]))
        source = ins[0]

        def pad(values):
            values[out] = F.pad(values[source], torch_pad)
        return pad

    def _op_max_pool_2d(self, op, ins, out):
        o = _options(op, tflite.Pool2DOptions)
        kernel, stride = (o.FilterHeight(), o.FilterWidth()), (o.StrideH(), o.StrideW())
        _, in_h, in_w, _ = self.shapes[ins[0]]
        pad = (0, 0, 0, 0)
        if o.Padding() == _SAME:
            top, bottom = _same_padding(in_h, kernel[0], stride[0])
            left, right = _same_padding(in_w, kernel[1], stride[1])
            pad = (left, right, top, bottom)
        source = ins[0]

        def max_pool(values):
            x = values[source]
            if any(pad):
                x = F.pad(x, pad, value=-float("inf"))
            values[out] = F.max_pool2d(x, kernel, stride)
        return max_pool

    def _op_reshape(self, op, ins, out):
        shape = (-1,) + tuple(self.shapes[out][1:])  # any batch size
        source = ins[0]
        four_d = len(self.shapes[source]) == 4

        def reshape(values):
            x = values[source]
            if four_d:
                x = x.permute(0, 2, 3, 1)  # back to NHWC order before flattening
            values[out] = x.reshape(shape)
        return reshape

    def _op_concatenation(self, op, ins, out):
        axis = _options(op, tflite.ConcatenationOptions).Axis()
        rank = len(self.shapes[out])
        if axis < 0:
            axis += rank
        if rank == 4:
            axis = (0, 2, 3, 1)[axis]  # NHWC axis -> NCHW axis

        def concatenation(values):
            values[out] = torch.cat([values[i] for i in ins], dim=axis)
        return concatenation

    def _forward(self, x):
        """The graph on an NHWC tensor: a tuple of outputs (NHWC where 4-D)."""
        values = {self.inputs[0]: x.permute(0, 3, 1, 2)}
        for step in self._steps:
            if step is not None:
                step(values)
        return tuple(values[i].permute(0, 2, 3, 1) if values[i].dim() == 4 else values[i]
                     for i in self.outputs)

    @torch.no_grad()
    def __call__(self, image):
        """Run on ``image``: an (N, H, W, C) float array or tensor; return NHWC numpy outputs."""
        x = torch.as_tensor(np.ascontiguousarray(image, dtype=np.float32)).to(self.device)
        return [y.cpu().numpy() for y in self._forward(x)]
