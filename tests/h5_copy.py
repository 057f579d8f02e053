"""copy_group for the python tests: h5py's Group.copy (HDF5's H5Ocopy) crashes on fallens'
sample run files with Debian's HDF5 1.10, so groups are copied value by value."""
import h5py


def copy_group(src, dst):
    """src's attributes, datasets and subgroups into the group dst, value by value."""
    dst.attrs.update(src.attrs)
    for name, obj in src.items():
        if isinstance(obj, h5py.Group):
            copy_group(obj, dst.create_group(name))
        else:
            dst[name] = obj[()]
            dst[name].attrs.update(obj.attrs)
