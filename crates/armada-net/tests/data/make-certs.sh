#!/bin/sh
# Makes test certificates with the openssl command, in DIR (the TLS tests call it):
#   make-certs.sh DIR ca NAME            a CA: NAME.pem and NAME-key.pem
#   make-certs.sh DIR cert NAME CA       a certificate for localhost (and 127.0.0.1) signed by
#                                        CA, for server and client use: NAME.pem, NAME-key.pem
# Keys are EC P-256; everything is valid for two days.
set -eu
dir=$1 what=$2 name=$3
cd "$dir"
openssl ecparam -name prime256v1 -genkey -noout -out "$name-key.pem"
case $what in
  ca)
    openssl req -x509 -new -key "$name-key.pem" -subj "/CN=$name" -days 2 -out "$name.pem"
    ;;
  cert)
    ca=$4
    openssl req -new -key "$name-key.pem" -subj /CN=localhost -out "$name.csr"
    printf 'subjectAltName=DNS:localhost,IP:127.0.0.1\nextendedKeyUsage=serverAuth,clientAuth\n' > "$name.ext"
    openssl x509 -req -in "$name.csr" -CA "$ca.pem" -CAkey "$ca-key.pem" -CAcreateserial \
      -days 2 -extfile "$name.ext" -out "$name.pem" 2>/dev/null
    ;;
  *)
    echo "make-certs.sh: expected ca or cert, found $what" >&2
    exit 2
    ;;
esac
