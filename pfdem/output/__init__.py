"""What a run writes: parallel HDF5 + XDMF for ParaView, histories, summary."""
