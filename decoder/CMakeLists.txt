parke_folder(decoder LIBS parke_protocol parke_common PkgConfig::DAV1D PkgConfig::PNG)
