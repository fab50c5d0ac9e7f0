parke_folder(decoder LIBS parke_protocol parke_common PkgConfig::AV PkgConfig::PNG)
