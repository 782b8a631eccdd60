"""The head-centre network: a small fully convolutional encoder-decoder that predicts, at a
quarter of the input's resolution, a heat map of head centres and each head's diameter.

Heads are found as the heat map's local maxima, as CenterNet finds object centres (Zhou, Wang
and Kraehenbuehl 2019, "Objects as Points", Sec. 3). The encoder goes down to 1/16 so that each
output cell sees a whole person and its surroundings (about 150 px): a head in an overhead view
is a small dark disc, and what tells it from a bag or a bollard is the body under it. The
decoder comes back to 1/4 through additive skips, as a feature pyramid does (Lin et al. 2017).

The cost is set by the target machine, one CPU core: about 0.19 GMAC for a 640 x 368 input.
The exported graph keeps to operators OpenCV 4.6's ONNX importer runs exactly: Conv, Relu,
Resize (nearest), Add, Slice, Sigmoid and Concat. Batch normalisation is folded into the
convolutions before export.
"""
import torch
from torch import nn
import torch.nn.functional as F

STRIDE = 4  # output cell, input pixels
PAD_MULTIPLE = 16  # input sides must be multiples of the encoder's total stride


def conv_bn(cin, cout, stride=1):
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout),
                         nn.ReLU(inplace=True))


class HeadNet(nn.Module):
    def __init__(self, width=1.0):
        super().__init__()
        c = [max(4, int(round(k * width))) for k in (12, 16, 32, 48)]
        self.stem = conv_bn(3, c[0], 2)  # 1/2
        self.down4 = conv_bn(c[0], c[1], 2)  # 1/4
        self.down8 = nn.Sequential(conv_bn(c[1], c[2], 2), conv_bn(c[2], c[2]))  # 1/8
        self.down16 = nn.Sequential(conv_bn(c[2], c[3], 2), conv_bn(c[3], c[3]),
                                    conv_bn(c[3], c[3]))  # 1/16
        self.lat8 = nn.Conv2d(c[3], c[2], 1)
        self.lat4 = nn.Conv2d(c[2], c[1], 1)
        self.mix4 = conv_bn(c[1], c[1])
        self.head = nn.Conv2d(c[1], 2, 1)
        # Start the heat map near the share of cells that hold a head, so the first steps are
        # not spent pushing every cell down (Lin et al. 2017, "Focal loss", Sec. 4.1).
        nn.init.constant_(self.head.bias, 0.0)
        with torch.no_grad():
            self.head.bias[0] = -4.6

    def forward(self, x):
        """x: N x 3 x H x W, BGR scaled to [-0.5, 0.5]. Returns N x 2 x H/4 x W/4: channel 0 the
        heat map's logits, channel 1 log2 of the head's diameter in input pixels."""
        s4 = self.down4(self.stem(x))
        s8 = self.down8(s4)
        s16 = self.down16(s8)
        u8 = F.relu(F.interpolate(self.lat8(s16), scale_factor=2.0, mode="nearest") + s8)
        u4 = F.relu(F.interpolate(self.lat4(u8), scale_factor=2.0, mode="nearest") + s4)
        return self.head(self.mix4(u4))


class Deployed(nn.Module):
    """What is exported: the heat map through a sigmoid beside the size, in one tensor."""

    def __init__(self, net):
        super().__init__()
        self.net = net

    def forward(self, x):
        y = self.net(x)
        return torch.cat([torch.sigmoid(y[:, 0:1]), y[:, 1:2]], dim=1)


def fold_batch_norm(module):
    """Replaces every Conv2d followed by BatchNorm2d in a Sequential by one Conv2d with the
    normalisation's affine map folded into its weights and bias (eval mode statistics)."""
    for name, child in module.named_children():
        if isinstance(child, nn.Sequential):
            items = list(child)
            out = []
            i = 0
            while i < len(items):
                layer = items[i]
                if (isinstance(layer, nn.Conv2d) and i + 1 < len(items)
                        and isinstance(items[i + 1], nn.BatchNorm2d)):
                    out.append(_fold(layer, items[i + 1]))
                    i += 2
                    continue
                fold_batch_norm(layer)
                out.append(layer)
                i += 1
            setattr(module, name, nn.Sequential(*out))
        else:
            fold_batch_norm(child)
    return module


def _fold(conv, bn):
    fused = nn.Conv2d(conv.in_channels, conv.out_channels, conv.kernel_size, conv.stride,
                      conv.padding, conv.dilation, conv.groups, bias=True)
    scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
    with torch.no_grad():
        fused.weight.copy_(conv.weight * scale.reshape(-1, 1, 1, 1))
        bias = conv.bias if conv.bias is not None else torch.zeros_like(bn.running_mean)
        fused.bias.copy_((bias - bn.running_mean) * scale + bn.bias)
    return fused


def macs(net, height, width):
    """Multiply-accumulates of one forward pass at H x W (convolutions only)."""
    total = 0

    def hook(m, inp, out):
        nonlocal total
        k = m.kernel_size[0] * m.kernel_size[1] * m.in_channels // m.groups
        total += out.numel() // out.shape[0] * k

    hooks = [m.register_forward_hook(hook) for m in net.modules() if isinstance(m, nn.Conv2d)]
    with torch.no_grad():
        net(torch.zeros(1, 3, height, width))
    for h in hooks:
        h.remove()
    return total
