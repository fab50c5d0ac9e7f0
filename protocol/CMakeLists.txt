parke_folder(protocol LIBS parke_common)
